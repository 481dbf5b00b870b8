"""A view's 3D scene as one standalone HTML file: viser's scene serialiser
(``server.scene.as_html()``) writes its whole browser client (one inline page) with the scene's
messages embedded, so the file opens from disk in a browser, with no server and no network: the
meshes, spheres, edges, arrowheads and labels can be orbited and zoomed, with the viewer's legend in
a corner (:func:`atlas.viewer.legend.legend_html`); the control panel and clicks need the live viewer.

viser serialises what is drawn on a server's shared scene, not a tab's own, so the scene is drawn
anew on a private loopback server and serialised there.
"""

from __future__ import annotations

from pathlib import Path

from topokit.files import write_text_atomic

from atlas.viewer import scene

LEGEND_STYLE = ("position:fixed;top:0.6em;left:0.6em;z-index:10;max-width:22em;padding:0.5em 0.7em;"
                "background:rgba(255,255,255,0.88);border-radius:4px;font-family:sans-serif;color:#222")


def scene_html(view, *, camera: str = "oblique", pose=None, color_by: str | None = None,
               threshold: float = scene.DEFAULT_THRESHOLD, meshes: bool = True, hidden=(),
               hemisphere: str = "both", selected: str | None = None) -> str:
    """The standalone HTML document of a view's scene.

    Parameters
    ----------
    view : atlas.viewer.views.View
        What to draw.
    camera : str
        The camera preset the page opens with (:data:`atlas.viewer.scene.CAMERA_PRESETS`).
    pose : dict, optional
        A camera of its own instead: ``position``, ``look_at`` and ``up`` triples and optionally
        ``fov`` in radians (a tab's camera).
    color_by, threshold, meshes
        As :class:`~atlas.viewer.app.Viewer`.
    hidden, hemisphere
        As :meth:`~atlas.viewer.app.Viewer.set_hidden`.
    selected : str, optional
        A region to draw in focus (its out- and in-edges in two colours, the others dimmed), as
        :meth:`~atlas.viewer.app.Viewer.select`; default none.

    Returns
    -------
    str
        A complete HTML document (about 0.8 MB of viser client plus the scene) with the legend.

    Examples
    --------
    >>> from atlas.viewer import views
    >>> html = scene_html(views.preset("net31"), meshes=False, hidden={"MOp"}, selected="MOs")
    >>> html.startswith("<!doctype html>"), "__VISER_EMBED_DATA__" in html, "out of MOs" in html
    (True, True, True)
    """
    from atlas.viewer.app import Viewer
    from atlas.viewer.legend import legend_html
    from atlas.viewer.server import LOOPBACK

    viewer = Viewer.start(LOOPBACK, 0, quiet=True, camera=camera, color_by=color_by, threshold=threshold,
                          meshes=meshes, panel_px=0)
    try:
        viewer.show(view)
        viewer.set_hidden(set(hidden) & set(view.nodes), hemisphere=hemisphere)
        if selected is not None:
            viewer.select(selected)
        if pose is not None:
            initial = viewer.server.initial_camera
            initial.fov = pose.get("fov", initial.fov)
            initial.position, initial.look_at, initial.up_direction = (tuple(pose[k]) for k in ("position", "look_at", "up"))
        page = viewer.server.scene.as_html()
        head, tail = page.rsplit("</body>", 1)
        return f'{head}<div id="topokit-legend" style="{LEGEND_STYLE}">{legend_html(viewer)}</div></body>{tail}'
    finally:
        viewer.stop()


def export_html(obj, path, **options) -> Path:
    """Write a standalone HTML file of the 3D scene of a view, LayeredGraph or Graph (atomically).

    Parameters
    ----------
    obj : atlas.viewer.views.View, topokit.LayeredGraph or topokit.Graph
        What to draw (a graph's nodes must be Allen acronyms; place other graphs with
        :func:`atlas.viewer.views.positioned`).
    path : str or pathlib.Path
        Where to write the file.
    **options
        As :func:`scene_html` (``camera``, ``color_by``, ``threshold``, ``meshes``, ...).

    Returns
    -------
    pathlib.Path
        The file written.

    Examples
    --------
    >>> import tempfile, atlas
    >>> out = export_html(atlas.presets.net46(), tempfile.mkdtemp() + "/net46.html", meshes=False)
    >>> out.read_text().count("__VISER_EMBED_DATA__") >= 1
    True
    """
    from atlas.viewer.views import View, view_of

    view = obj if isinstance(obj, View) else view_of(obj)
    text = scene_html(view, **options)
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    return write_text_atomic(path, text)
