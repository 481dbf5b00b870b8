"""The browser's control panel: what to show, threshold, colours, toggles, the region tree and
hemisphere, search, camera, legend, saving a view (JSON file or link) and a PNG.

Every control calls one :class:`~atlas.viewer.app.Viewer` method; the panel only holds widgets and
refreshes its status line, legend and region panel after every change. Errors from a source (e.g. a
community number past the last one) are shown in the status line instead of failing the callback.
:func:`serve_tabs` gives every browser tab its own viewer and panel, restoring the view a link
(:mod:`atlas.viewer.share`) carries; :func:`view_graph` serves one graph placed by hand.
"""

from __future__ import annotations

import json
import math
from pathlib import Path

from topokit.errors import TopokitError, UnknownNameError
from topokit.validation import check_choice

from atlas.viewer import scene, share, views
from atlas.viewer.legend import legend_html
from atlas.viewer.regiontree import RegionTree

LABELS = {"connectome": "Whole connectome (213)", "both-hemispheres": "Both hemispheres (426)", "net31": "NET-31", "net46": "NET-46", "net49": "NET-49",
          "net46-authors": "NET-46 (authors' 720 edges)", "netrand": "NET-Rand",
          "community": "Link community", "candidate": "topokit.select candidate", "file": "Graph file"}
SLIDER_DECADES = 6  # the threshold slider reaches down to 1e-6 of the strongest edge (the number box to 0)
PROMPT = "Click a region, or search for one."
STATE_KEYS = ("source", "height", "community", "rank", "seed", "color_by", "meshes", "centroids", "edges", "threshold",
              "hemisphere")
GIVEN = "given"  # the source of a panel built for one fixed view


def status_text(viewer, seconds: float | None = None) -> str:
    """``NET-46: 46 regions, 1771 edges, 1104 drawn at >= 0.05`` (and the time the view took)."""
    v, summary = viewer.view, viewer.drawn_summary()
    text = f"{v.name}: {v.n_nodes} regions, {v.n_edges} edges, {summary['drawn']} drawn at >= {viewer.threshold:.3g}"
    if seconds is not None:
        text += f"; {1000 * seconds:.0f} ms"
    return text + (f"  \n{v.note}" if v.note else "")


def build_gui(viewer, *, initial: str = "connectome", path=None, height: float = 0.8, community_k: int | None = None,  # noqa: C901  one panel, built top to bottom
              rank: int = 1, seed: int = 0, view: views.View | None = None) -> dict:
    """Add the control panel to ``viewer``'s tab (or server) and show the ``initial`` source.

    Parameters
    ----------
    viewer : atlas.viewer.app.Viewer
        The viewer whose tab (or server) gets the panel.
    initial : str
        The source shown first (:data:`atlas.viewer.views.SOURCES`, or ``file`` with ``path``).
    path : str or pathlib.Path, optional
        A graph file the panel offers as a source.
    height, community_k, rank, seed
        The first cut height, community number, candidate rank and NET-Rand seed
        (see :func:`atlas.viewer.views.build`); ``community_k`` None (the default): the largest
        community a person can read (:func:`atlas.viewer.views.readable_community`), found when the
        community view is first shown.
    view : atlas.viewer.views.View, optional
        Show only this view (e.g. a graph placed by hand); the panel then offers no other source.

    Returns
    -------
    dict
        The widget handles by name, the dropdown label -> source map under ``labels`` and the
        :class:`~atlas.viewer.regiontree.RegionTree` under ``tree``.

    Examples
    --------
    >>> from atlas.viewer import Viewer
    >>> viewer = Viewer.start(port=0, quiet=True)
    >>> w = build_gui(viewer, initial="net46")
    >>> w["status"].content.split(";")[0]
    'NET-46: 46 regions, 872 edges, 294 drawn at >= 0.05'
    >>> viewer.stop()
    """
    gui = viewer.api.gui
    if view is not None:
        labels = {view.name: GIVEN}
        initial = GIVEN
    else:
        sources = [*views.SOURCES, *(["file"] if path is not None else [])]
        labels = {LABELS[s] if s != "file" else f"File: {Path(path).name}": s for s in sources}
    allen = view is None or view.allen
    w: dict = {}
    with gui.add_folder("View"):
        w["source"] = gui.add_dropdown("Show", list(labels), initial_value=_label(labels, initial))
        w["height"] = gui.add_slider("Cut height", 0.0, 1.0, 0.01, views.check_height(height), visible=allen,
                                     hint="link-community cut (1 - similarity) for the community view and the "
                                     "region panel; the paper cuts at 0.8")
        w["community"] = gui.add_number("Community #", community_k or 1, min=1, step=1, visible=False,
                                        hint="1 = largest")
        w["rank"] = gui.add_number("Candidate #", rank, min=1, step=1, visible=False, hint="1 = best ranked")
        w["seed"] = gui.add_number("NET-Rand seed", seed, min=0, step=1, visible=False)
        w["status"] = gui.add_markdown("")
        w["reveal"] = gui.add_button("Show them", visible=False, hint="lower the threshold to the strongest edge")
    with gui.add_folder("Display"):
        w["log_threshold"] = gui.add_slider("Min strength (log10)", -3.0, 1.0, 0.01, -1.3,
                                            hint="edges weaker than 10^this are hidden (log scale)")
        w["threshold"] = gui.add_number("Min strength", viewer.threshold, min=0.0, step=0.001,
                                        hint="edges weaker than this are hidden (paper: 0.05; 0 shows all)")
        w["color_by"] = gui.add_dropdown("Colour by", list(scene.COLOR_BY) if allen else ["role"],
                                         initial_value=viewer.color_by if allen else "role")
        w["meshes"] = gui.add_checkbox("Region meshes", viewer.show_meshes, visible=allen)
        w["centroids"] = gui.add_checkbox("Centroids", viewer.show_centroids)
        w["edges"] = gui.add_checkbox("Edges", viewer.show_edges)
        w["legend"] = gui.add_html("")
    w["tree"] = tree = RegionTree(gui, viewer)
    w["hemisphere"] = tree.hemisphere
    with gui.add_folder("Region"):
        w["search"] = gui.add_text("Search", "", hint="acronym or part of a name, e.g. MOp or thalamus")
        w["matches"] = gui.add_markdown("")
        w["info"] = gui.add_markdown(PROMPT)
        w["clear"] = gui.add_button("Clear selection")
    w["camera"] = gui.add_button_group("Camera", [p.capitalize() for p in scene.CAMERA_PRESETS])
    if viewer.client is not None:
        with gui.add_folder("Save", expand_by_default=False):
            w["png"] = gui.add_button("PNG of the scene")
            w["html"] = gui.add_button("HTML of the scene", hint="one file that opens in a browser without the "
                                       "viewer: orbit and zoom, no panel")
            w["save"] = gui.add_button("Save view (JSON)")
            w["restore"] = gui.add_upload_button("Restore view (JSON)", mime_type="application/json")
            w["link"] = gui.add_button("Link to this view", hint="puts the view in the address bar and below")
            w["url"] = gui.add_text("Link", "", hint="open this URL (another tab, another person) to see this view")
    syncing = []  # non-empty while the panel itself moves its widgets to follow the viewer
    readable = [community_k is None]  # the community number is still to be worked out
    own: dict = {}  # a graph file's own link communities, found on the first click

    def sync_threshold() -> None:
        lo, hi = scene.threshold_range(viewer.view.weights)
        slider = w["log_threshold"]
        low, high = math.floor(math.log10(max(lo, hi * 10 ** -SLIDER_DECADES)) * 10) / 10, math.ceil(math.log10(hi) * 10) / 10
        syncing.append(True)
        try:
            slider.min, slider.max = low, high
            slider.value = min(max(math.log10(viewer.threshold) if viewer.threshold > 0 else low, low), high)
            w["threshold"].value = viewer.threshold
        finally:
            syncing.pop()

    def refresh(_viewer, seconds=None) -> None:
        if viewer.view is None:
            return
        summary = viewer.drawn_summary()
        w["status"].content = status_text(viewer, seconds)
        hidden = summary["drawn"] == 0 and viewer.view.n_edges > 0
        by_threshold = hidden and summary["joining_shown"] > 0
        if by_threshold:
            w["status"].content += (f"  \n**0 of the {summary['joining_shown']} edges between the regions shown pass the "
                                    f"threshold {viewer.threshold:.3g}**; the strongest is {summary['strongest']:.3g}")
            w["reveal"].label = f"Show them (threshold {_floor3(summary['strongest']):.3g})"
        elif hidden:  # the hemisphere or the hidden regions leave no edge, whatever the threshold
            w["status"].content += (f"  \n**No edge joins two regions shown** (hemisphere: {viewer.hemisphere}; "
                                    f"{len(viewer.hidden)} regions hidden): show both hemispheres or fewer hidden regions")
        w["reveal"].visible = by_threshold
        w["legend"].content = legend_html(viewer)
        w["info"].content = viewer.selected.to_markdown() + communities_note() if viewer.selected else PROMPT
        if w["color_by"].value != viewer.color_by:  # each view's default colouring
            syncing.append(True)
            try:
                w["color_by"].value = viewer.color_by
            finally:
                syncing.pop()
        for key in ("meshes", "centroids", "edges"):  # after a set_visible from Python
            if w[key].value != getattr(viewer, f"show_{key}"):
                w[key].value = getattr(viewer, f"show_{key}")
        tree.sync()

    def show(_=None) -> None:
        source = labels[w["source"].value]
        for key, used_by in (("community", "community"), ("rank", "candidate"), ("seed", "netrand")):
            w[key].visible = source == used_by
        if source == "community" and readable:
            readable.clear()
            syncing.append(True)
            try:
                w["community"].value = views.readable_community(w["height"].value)
            finally:
                syncing.pop()
        try:
            shown = view if source == GIVEN else views.build(
                source, height=w["height"].value, community_k=int(w["community"].value), rank=int(w["rank"].value),
                seed=int(w["seed"].value), path=path)
            seconds = viewer.show(shown)
        except TopokitError as exc:
            w["status"].content = f"**{exc}**"
            return
        tree.rebuild()
        sync_threshold()
        refresh(viewer, seconds)

    def search(_) -> None:
        found = scene.search_regions(w["search"].value, viewer.regions)
        w["matches"].content = ", ".join(found) if found else ("no region matches" if w["search"].value else "")
        if found:
            viewer.select(viewer.view.nodes[list(viewer.regions.acronym).index(found[0])])

    def set_threshold(value: float) -> None:
        viewer.set_threshold(value)
        sync_threshold()

    def height(_) -> None:
        if labels[w["source"].value] == "community":
            show()
        elif viewer.selected is not None:
            viewer.select(viewer.selected.node)  # its memberships at the new height

    for key in ("source", "community", "rank", "seed"):
        w[key].on_update(lambda _: syncing or show())
    w["height"].on_update(height)
    w["labels"] = labels
    w["log_threshold"].on_update(lambda _: syncing or set_threshold(_floor3(10 ** w["log_threshold"].value)))
    w["threshold"].on_update(lambda _: syncing or set_threshold(max(0.0, float(w["threshold"].value))))
    w["reveal"].on_click(lambda _: set_threshold(_floor3(viewer.drawn_summary()["strongest"])))
    w["color_by"].on_update(lambda _: syncing or viewer.set_color_by(w["color_by"].value))
    for key in ("meshes", "centroids", "edges"):
        w[key].on_update(lambda _, key=key: viewer.set_visible(**{key: w[key].value}))
    w["search"].on_update(search)
    w["clear"].on_click(lambda _: viewer.select(None))
    w["camera"].on_click(lambda _: viewer.set_camera(w["camera"].value.lower()))
    if viewer.client is not None:
        client = viewer.client
        # save_immediately: the browser saves the file (viser's default is a link in a notification)
        w["png"].on_click(lambda _: client.send_file_download(
            "topokit-view.png", _png(client.get_render(client.camera.image_height or 800,
                                                       client.camera.image_width or 1280, transport_format="png")),
            save_immediately=True))
        w["html"].on_click(lambda _: client.send_file_download(
            "topokit-view.html", scene_html(viewer).encode(), save_immediately=True))
        w["save"].on_click(lambda _: client.send_file_download(
            "topokit-view.json", json.dumps(view_state(viewer, w), indent=1).encode(), save_immediately=True))
        w["restore"].on_upload(lambda _: restore_view(viewer, w, json.loads(w["restore"].value.content)))

        def link(_) -> None:
            query = share.to_query(view_state(viewer, w))
            w["url"].value = f"{viewer.url}?{query}"
            share.show_in_address_bar(client, query)

        w["link"].on_click(link)
    def cut():
        """The partition whose link communities the region panel lists: a graph file's own, else
        the shipped connectome's, at the chosen height; None for a file with too few links."""
        height = round(w["height"].value, 4)
        if labels[w["source"].value] != "file":
            return views.community_cut(height)
        if "found" not in own:
            from topokit.linkcomm import link_communities

            try:
                own["found"] = link_communities(viewer.view.graph)
            except TopokitError:
                own["found"] = None
        return None if own["found"] is None else own["found"].cut(height)

    def memberships(node):
        part, own_graph = cut(), labels[w["source"].value] == "file"
        return () if part is None else views.memberships(part, [node], viewer.view.nodes if own_graph else None)[node]

    def communities_note() -> str:
        if labels[w["source"].value] != "file":
            return f" (of the shipped connectome at h={w['height'].value:g})"
        if cut() is None:
            return f" ({Path(path).name} has too few links for link communities)"
        return f" (of {Path(path).name} itself at h={w['height'].value:g})"

    viewer.on_change(refresh)
    if allen:
        viewer.memberships = memberships
    show()
    return w


def scene_html(viewer) -> str:
    """The standalone HTML of what ``viewer`` draws now (its focus and legend too), from its tab's
    camera (:mod:`atlas.viewer.export`)."""
    from atlas.viewer import export

    return export.scene_html(viewer.view, camera=viewer.camera, pose=camera_pose(viewer), color_by=viewer.color_by,
                             threshold=viewer.threshold, meshes=viewer.show_meshes, hidden=viewer.hidden,
                             hemisphere=viewer.hemisphere, selected=viewer.selected and viewer.selected.node)


def camera_pose(viewer) -> dict | None:
    """The tab's camera as ``position``, ``look_at``, ``up`` (lists) and ``fov`` (radians); None for a
    viewer on a whole server."""
    if viewer.client is None:
        return None
    camera = viewer.client.camera
    pose = {k: [float(x) for x in getattr(camera, attr)]
            for k, attr in (("position", "position"), ("look_at", "look_at"), ("up", "up_direction"))}
    return {**pose, "fov": float(camera.fov)}


def view_state(viewer, w: dict) -> dict:
    """What a saved view holds: the panel's choices, the threshold, the selection, the tab's camera."""
    state = {k: w[k].value for k in STATE_KEYS[1:]}
    state.update(source=w["labels"][w["source"].value], threshold=viewer.threshold,
                 selected=viewer.selected.node if viewer.selected else None, hidden=sorted(viewer.hidden))
    if viewer.client is not None:
        state["camera"] = camera_pose(viewer)
    return state


def restore_view(viewer, w: dict, state: dict) -> None:
    """Apply a :func:`view_state` dict through the panel (so the panel shows what is drawn)."""
    if "source" in state:
        w["source"].value = _label(w["labels"], state["source"])
    for key, choices in (("color_by", w["color_by"].options), ("hemisphere", scene.HEMISPHERES)):
        if key in state:
            check_choice(key.replace("color_by", "colouring"), state[key], choices)
    for key in STATE_KEYS[1:]:
        if key in state:
            w[key].value = state[key]
    if "hidden" in state:
        viewer.set_hidden(set(state["hidden"]) & set(viewer.view.nodes))
    if state.get("selected") in viewer.view.nodes:
        viewer.select(state["selected"])
    if "camera" in state and viewer.client is not None:
        camera, pose = viewer.client.camera, state["camera"]
        if "fov" in pose:
            camera.fov = pose["fov"]
        camera.position, camera.look_at, camera.up_direction = (tuple(pose[k]) for k in ("position", "look_at", "up"))


def serve_tabs(server, options: dict, **gui_args) -> dict:
    """Give every tab that connects to ``server`` its own :class:`~atlas.viewer.app.Viewer` (with
    ``options``) and panel (``gui_args``, see :func:`build_gui`); returns the live ``client_id ->
    viewer`` map."""
    from atlas.viewer.app import Viewer

    tabs: dict = {}

    def connect(client) -> None:
        query = share.page_query(client)
        try:
            state, problem = (share.from_query(query) if query else {}), None
        except TopokitError as exc:
            state, problem = {}, exc
        # a link's camera is already the page's (viser reads it from the URL): framing a preset now
        # could land after it, and re-sending the pose is skipped when the tab has just reported it
        viewer = Viewer(server, client, **options, page_camera="camera" in state)
        tabs[client.client_id] = viewer
        w = build_gui(viewer, **gui_args)
        if state:
            try:
                restore_view(viewer, w, {k: v for k, v in state.items() if k != "camera"})
            except TopokitError as exc:
                problem = exc
        if problem is not None:
            w["status"].content += f"  \n**the link's view was not restored: {problem}**"

    server.on_client_connect(connect)
    server.on_client_disconnect(lambda client: tabs.pop(client.client_id, None))
    return tabs


def view_graph(graph, positions, *, name: str | None = None, host: str = "127.0.0.1", port: int = 8080,
               threshold: float = scene.DEFAULT_THRESHOLD, camera: str = "oblique", quiet: bool = False):
    """Serve a graph whose nodes are not Allen regions in the 3D browser: each node at its given
    position, directed edges with arrowheads, the same colours, legend, threshold, region tree and
    search as the connectome, no brain meshes.

    Parameters
    ----------
    graph : topokit.Graph or topokit.LayeredGraph
        The graph (a LayeredGraph's signs in teal / magenta, otherwise edges coloured by strength).
    positions : array_like of shape (n, 3), or mapping of node name to (x, y, z)
        Node positions in any unit (fitted to the screen, see :func:`atlas.viewer.views.positioned`).
    name : str, optional
        The view's name (default: the graph's).
    host, port
        Where to serve (see :func:`atlas.viewer.server.start_server`).
    threshold : float
        Edges weaker than this are hidden at first.
    camera : str
        The first camera preset (:data:`atlas.viewer.scene.CAMERA_PRESETS`).
    quiet : bool
        Print nothing about the port.

    Returns
    -------
    atlas.viewer.app.Viewer
        The running viewer (its ``url``; ``stop()`` ends the server). Every tab shares its panel.

    Examples
    --------
    >>> import numpy as np, topokit
    >>> g = topokit.from_numpy(np.array([[0, 1.0], [0.5, 0]]), nodes=["AVA", "AVB"])
    >>> viewer = view_graph(g, [[0, 0, 0], [1, 0, 0]], port=0, quiet=True)
    >>> viewer.scene_counts()["segments_drawn"], viewer.handle("/regions/meshes") is None
    (2, True)
    >>> viewer.stop()
    """
    from atlas.viewer.app import Viewer

    view = views.positioned(graph, positions, name)  # checked before a server starts
    viewer = Viewer.start(host, port, threshold=threshold, camera=camera, quiet=quiet)
    build_gui(viewer, view=view)
    return viewer


def _floor3(x: float) -> float:
    """``x`` rounded down to 3 significant digits (a threshold that still shows an edge of weight x)."""
    if x <= 0:
        return 0.0
    scale = 10 ** (math.floor(math.log10(x)) - 2)
    return min(x, math.floor(x / scale) * scale)


def _png(image) -> bytes:
    import io

    from PIL import Image

    from atlas.viewer.screenshot import on_background

    buffer = io.BytesIO()
    Image.fromarray(on_background(image)).save(buffer, format="PNG")
    return buffer.getvalue()


def _label(labels: dict, source: str) -> str:
    for label, s in labels.items():
        if s == source:
            return label
    raise UnknownNameError("view source", source, list(labels.values()))
