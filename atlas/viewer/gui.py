"""The browser's control panel: what to show, threshold, colours, toggles, search, camera.

Every control calls one :class:`~atlas.viewer.app.Viewer` method; the panel only holds widgets.
Errors from a source (e.g. a community number past the last one) are shown in the status line
instead of failing the callback.
"""

from __future__ import annotations

from pathlib import Path

from atlas.viewer import scene, views
from topokit.errors import TopokitError, UnknownNameError

LABELS = {"connectome": "Whole connectome (213)", "net31": "NET-31", "net46": "NET-46", "net49": "NET-49",
          "net46-authors": "NET-46 (authors' 720 edges)", "netrand": "NET-Rand",
          "community": "Link community", "candidate": "topokit.select candidate", "file": "Graph file"}


def build_gui(viewer, *, initial: str = "connectome", path=None, height: float = 0.8, community_k: int = 1,
              rank: int = 1, seed: int = 0) -> dict:
    """Add the control panel to ``viewer``'s server and show the ``initial`` source (with these
    parameters, see :func:`atlas.viewer.views.build`); returns the widget handles."""
    gui = viewer.server.gui
    sources = [*views.SOURCES, *(["file"] if path is not None else [])]
    labels = {LABELS[s] if s != "file" else f"File: {Path(path).name}": s for s in sources}
    w: dict = {}
    with gui.add_folder("View"):
        w["source"] = gui.add_dropdown("Show", list(labels), initial_value=_label(labels, initial))
        w["height"] = gui.add_slider("Cut height", 0.05, 1.0, 0.05, height,
                                     hint="link-community cut (1 - similarity) for the community view and the "
                                     "region panel; the paper cuts at 0.8")
        w["community"] = gui.add_number("Community #", community_k, min=1, step=1, visible=False, hint="1 = largest")
        w["rank"] = gui.add_number("Candidate #", rank, min=1, step=1, visible=False, hint="1 = best ranked")
        w["seed"] = gui.add_number("NET-Rand seed", seed, min=0, step=1, visible=False)
        w["status"] = gui.add_markdown("")
    with gui.add_folder("Display"):
        w["threshold"] = gui.add_slider("Min strength", 0.0, 2.0, 0.01, viewer.threshold,
                                        hint="edges weaker than this are hidden (paper: 0.05)")
        w["color_by"] = gui.add_dropdown("Colour by", list(scene.COLOR_BY), initial_value=viewer.color_by)
        w["meshes"] = gui.add_checkbox("Region meshes", viewer.show_meshes)
        w["centroids"] = gui.add_checkbox("Centroids", viewer.show_centroids)
        w["edges"] = gui.add_checkbox("Edges", viewer.show_edges)
    with gui.add_folder("Region"):
        w["search"] = gui.add_text("Search", "", hint="acronym or part of a name, e.g. MOp or thalamus")
        w["matches"] = gui.add_markdown("")
        w["info"] = gui.add_markdown("Click a region, or search for one.")
        w["clear"] = gui.add_button("Clear selection")
    w["camera"] = gui.add_button_group("Camera", [p.capitalize() for p in scene.CAMERA_PRESETS])

    def show(_=None) -> None:
        source = labels[w["source"].value]
        for key, used_by in (("community", "community"), ("rank", "candidate"), ("seed", "netrand")):
            w[key].visible = source == used_by
        try:
            view = views.build(source, height=w["height"].value, community_k=int(w["community"].value),
                               rank=int(w["rank"].value), seed=int(w["seed"].value), path=path)
            seconds = viewer.show(view)
        except TopokitError as exc:
            w["status"].content = f"**{exc}**"
            return
        counts = viewer.scene_counts()
        w["status"].content = (f"{view.name}: {view.n_nodes} regions, {view.n_edges} edges, "
                               f"{counts['segments_drawn']} drawn; {counts['scene_nodes']} scene nodes; "
                               f"{1000 * seconds:.0f} ms" + (f"  \n{view.note}" if view.note else ""))

    def search(_) -> None:
        found = scene.search_regions(w["search"].value, viewer.regions)
        w["matches"].content = ", ".join(found) if found else ("no region matches" if w["search"].value else "")
        if found:
            viewer.select(viewer.view.nodes[list(viewer.regions.acronym).index(found[0])])

    def threshold(_) -> None:
        viewer.set_threshold(w["threshold"].value)
        show_selected(viewer.selected)

    def show_selected(selection) -> None:
        w["info"].content = selection.to_markdown() if selection else "Click a region, or search for one."

    def height(_) -> None:
        if labels[w["source"].value] == "community":
            show()
        elif viewer.selected is not None:
            viewer.select(viewer.selected.node)  # its memberships at the new height

    for key in ("source", "community", "rank", "seed"):
        w[key].on_update(show)
    w["height"].on_update(height)
    w["threshold"].on_update(threshold)
    w["color_by"].on_update(lambda _: viewer.set_color_by(w["color_by"].value))
    for key in ("meshes", "centroids", "edges"):
        w[key].on_update(lambda _, key=key: viewer.set_visible(**{key: w[key].value}))
    w["search"].on_update(search)
    w["clear"].on_click(lambda _: viewer.select(None))
    w["camera"].on_click(lambda _: viewer.set_camera(w["camera"].value.lower()))
    viewer.on_select(show_selected)
    # the panel lists a region's link communities at the chosen height
    viewer.memberships = lambda node: views.memberships(views.community_cut(round(w["height"].value, 4)), [node])[node]
    show()
    return w


def _label(labels: dict, source: str) -> str:
    for label, s in labels.items():
        if s == source:
            return label
    raise UnknownNameError("view source", source, list(labels.values()))
