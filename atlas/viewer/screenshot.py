"""PNG screenshots without a person: headless Chromium opens the running viewer, the page renders
the scene with software WebGL (SwiftShader), and viser hands the canvas back to the server
(``ClientHandle.get_render``), so the image holds the 3D scene only, not the control panel.

Needs the ``playwright`` Python package and a system Chromium (Debian: ``apt-get install chromium``;
``playwright install`` is not needed and not used). Set ``TOPOKIT_CHROMIUM`` to use another binary.
"""

from __future__ import annotations

import os
import shutil
import time
from contextlib import contextmanager
from pathlib import Path

import numpy as np

from topokit.errors import ConstraintError
from topokit.files import atomic_path

from atlas.viewer.scene import BACKGROUND

CHROMIUM_ARGS = ("--no-sandbox", "--disable-gpu", "--disable-background-networking", "--disable-component-update",
                 "--disable-sync", "--no-first-run", "--use-angle=swiftshader", "--enable-unsafe-swiftshader")
MIN_CONTENT = 0.002  # a render with fewer non-background pixels than this is called blank
SETTLE_TRIES, SETTLE_PAUSE_S = 6, 0.5


def find_chromium() -> str | None:
    """``$TOPOKIT_CHROMIUM``, else ``chromium`` / ``chromium-browser`` on the PATH, else None."""
    env = os.environ.get("TOPOKIT_CHROMIUM")
    if env:
        return env if Path(env).exists() else None
    return shutil.which("chromium") or shutil.which("chromium-browser")


@contextmanager
def headless_page(url: str, width: int = 1280, height: int = 800, chromium: str | None = None, on_request=None):
    """A Playwright page of headless Chromium with software WebGL, opened at ``url``;
    ``on_request(url)`` is called for every HTTP request and WebSocket the page opens."""
    try:
        from playwright.sync_api import Error as PlaywrightError
        from playwright.sync_api import sync_playwright
    except ImportError:
        raise ConstraintError("screenshots need the playwright package: pip install playwright "
                              "(the browser is the system chromium; no 'playwright install')") from None
    executable = chromium or find_chromium()
    if executable is None:
        raise ConstraintError("no Chromium found: install it (Debian: apt-get install chromium) "
                              "or set TOPOKIT_CHROMIUM=/path/to/chromium")
    with sync_playwright() as pw:
        try:
            browser = pw.chromium.launch(executable_path=executable, args=list(CHROMIUM_ARGS), headless=True)
        except PlaywrightError as exc:
            raise ConstraintError(f"could not start {executable} headless: {str(exc).splitlines()[0]}") from None
        try:
            page = browser.new_page(viewport={"width": width, "height": height})
            if on_request is not None:
                page.on("request", lambda request: on_request(request.url))
                page.on("websocket", lambda socket: on_request(socket.url))
            page.goto(url)
            yield page
        finally:
            browser.close()


def wait_for_client(server, timeout: float = 30.0, *, ignore=()):
    """The first client connected to ``server`` whose id is not in ``ignore`` (the tabs that were
    open before), waiting up to ``timeout`` seconds."""
    deadline = time.monotonic() + timeout
    ignore = set(ignore)
    while time.monotonic() < deadline:
        clients = {i: c for i, c in server.get_clients().items() if i not in ignore}
        if clients:
            return clients[min(clients)]
        time.sleep(0.05)
    raise ConstraintError(f"no browser connected to the viewer within {timeout:g} s")


def content_fraction(image: np.ndarray, background=BACKGROUND, tolerance: int = 8) -> float:
    """Share of pixels whose colour differs from ``background`` by more than ``tolerance``."""
    rgb = np.asarray(image)[..., :3].astype(np.int16)
    return float((np.abs(rgb - np.asarray(background, dtype=np.int16)).max(axis=-1) > tolerance).mean())


def on_background(rgba: np.ndarray) -> np.ndarray:
    """An RGBA render composited on the viewer's white background, RGB uint8 (RGB passes through)."""
    if rgba.shape[-1] == 3:
        return np.asarray(rgba, dtype=np.uint8)
    alpha = rgba[..., 3:4].astype(np.float64) / 255.0
    rgb = rgba[..., :3] * alpha + np.asarray(BACKGROUND, dtype=np.float64) * (1.0 - alpha)
    return np.rint(rgb).astype(np.uint8)


def settled_render(client, width: int, height: int, *, timeout: float = 60.0, tries: int = SETTLE_TRIES) -> np.ndarray:
    """Render until two consecutive frames agree (mean difference < 1 level): the first frames
    after a page loads can miss the environment lighting or show stale hover outlines."""
    previous = on_background(client.get_render(height, width, transport_format="png", timeout=timeout))
    for _ in range(tries - 1):
        time.sleep(SETTLE_PAUSE_S)
        current = on_background(client.get_render(height, width, transport_format="png", timeout=timeout))
        if np.abs(current.astype(np.int16) - previous).mean() < 1.0:
            return current
        previous = current
    return previous


def render(viewer, width: int = 1280, height: int = 800, *, timeout: float = 60.0) -> np.ndarray:
    """The viewer's scene from its current camera preset, rendered in headless Chromium, RGB uint8.

    A headless Chromium tab opens :attr:`~atlas.viewer.app.Viewer.url`, the camera preset is set
    again to frame the brain for the tab's size (every tab's camera moves), and frames are
    rendered with software WebGL until two in a row agree. The image is the 3D scene only, not the
    control panel, composited on the viewer's white background. Takes seconds (about 8 s for
    NET-31 at 640 x 400 on one CPU core); needs the ``playwright`` package and a system Chromium
    (``$TOPOKIT_CHROMIUM``, else ``chromium`` on the PATH).

    Parameters
    ----------
    viewer : atlas.viewer.app.Viewer
        A viewer drawing on its server's shared scene (:meth:`~atlas.viewer.app.Viewer.start`),
        with a view shown.
    width, height : int, optional
        The image size in pixels; default 1280 x 800.
    timeout : float, optional
        Seconds to wait for the tab to connect, and for each frame; default 60.

    Returns
    -------
    numpy.ndarray of uint8, shape (height, width, 3)
        The RGB image.

    Raises
    ------
    topokit.errors.ConstraintError
        When playwright or Chromium is missing (saying what to install), Chromium does not start,
        or no tab connects within ``timeout``.

    See Also
    --------
    snapshot : A PNG of a view in one call.

    Examples
    --------
    A render needs Chromium and takes seconds, so it is not run here:

    >>> from atlas.viewer import Viewer, views
    >>> viewer = Viewer.start(port=0, quiet=True, panel_px=0)
    >>> seconds = viewer.show(views.preset("net31"))
    >>> image = render(viewer, 640, 400)  # doctest: +SKIP
    >>> image.shape, image.dtype  # doctest: +SKIP
    ((400, 640, 3), dtype('uint8'))
    >>> viewer.stop()
    """
    open_before = set(viewer.server.get_clients())  # a person's tabs: render the headless one
    with headless_page(viewer.url, width, height):
        client = wait_for_client(viewer.server, timeout, ignore=open_before)
        viewer.set_camera(viewer.camera)  # framed for this tab's size
        return settled_render(client, width, height, timeout=timeout)


def screenshot(viewer, path, width: int = 1280, height: int = 800, *, timeout: float = 60.0) -> Path:
    """Write the viewer's scene as a PNG (atomically); raises if the render came back blank."""
    from PIL import Image

    image = render(viewer, width, height, timeout=timeout)
    if content_fraction(image) < MIN_CONTENT:
        raise ConstraintError("the headless render came back blank: Chromium's software WebGL "
                              "(SwiftShader) did not draw; check that chromium runs with --enable-unsafe-swiftshader")
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    with atomic_path(path) as tmp:
        Image.fromarray(image).save(tmp, format="PNG")
    return path


def snapshot(obj, path, *, width: int = 1280, height: int = 800, camera: str = "oblique", color_by: str | None = None,
             threshold: float | None = None, meshes: bool = True, timeout: float = 120.0) -> Path:
    """PNG of a :class:`~atlas.viewer.views.View`, :class:`topokit.LayeredGraph` or :class:`topokit.Graph`.

    A loopback viewer without a control panel is started on a free port, the view shown, rendered
    in headless Chromium (:func:`render`) and written, and the viewer stopped: a report's 3D
    figure in one call. The options are checked before any server starts. Needs the
    ``playwright`` package and a system Chromium (``$TOPOKIT_CHROMIUM``, else ``chromium`` on the
    PATH); takes seconds (about 9 s for NET-46 at 640 x 400 on one CPU core).

    Parameters
    ----------
    obj : atlas.viewer.views.View, topokit.LayeredGraph or topokit.Graph
        What to draw; a graph's nodes must be Allen region acronyms (``X_L`` for the left
        hemisphere); place other graphs with :func:`atlas.viewer.views.positioned`.
    path : str or pathlib.Path
        The PNG to write (atomically; its folder is created).
    width, height : int, optional
        The image size in pixels; default 1280 x 800.
    camera : {"oblique", "dorsal", "lateral", "anterior"}, optional
        The camera preset; default ``"oblique"``.
    color_by : {"role", "allen", "division"}, optional
        How regions are coloured; default None: the view's own default
        (:attr:`atlas.viewer.views.View.default_color_by`).
    threshold : float, optional
        Edges weaker than this are not drawn, >= 0; default None:
        :data:`atlas.viewer.scene.DEFAULT_THRESHOLD` (0.05).
    meshes : bool, optional
        Whether the region meshes are drawn; default True.
    timeout : float, optional
        Seconds to wait for the headless tab to connect, and for each frame; default 120.

    Returns
    -------
    pathlib.Path
        ``path``.

    Raises
    ------
    topokit.errors.ConstraintError
        When ``obj`` is not a View or graph, ``threshold`` is negative, playwright or Chromium is
        missing (saying what to install), no tab connects within ``timeout``, or the render came
        back blank (software WebGL did not draw); nothing is written then.
    topokit.errors.UnknownNameError
        When ``camera`` or ``color_by`` is not one of its choices.
    topokit.errors.InvalidGraphError
        When a node of the graph is not an Allen region acronym (naming every such node).

    See Also
    --------
    render : The image of a running viewer, as an array.
    atlas.viewer.export.export_html : The scene as a standalone HTML file instead.

    Examples
    --------
    A PNG needs Chromium and takes seconds, so it is not made here:

    >>> import atlas
    >>> png = snapshot(atlas.presets.net46(), "net46.png", width=640, height=400)  # doctest: +SKIP
    >>> png.name  # doctest: +SKIP
    'net46.png'

    Without Chromium (here a ``TOPOKIT_CHROMIUM`` that does not exist) it says what to install:

    >>> from unittest import mock
    >>> with mock.patch.dict("os.environ", TOPOKIT_CHROMIUM="/no/such/chromium"):
    ...     snapshot(atlas.presets.net46(), "net46.png", meshes=False)
    Traceback (most recent call last):
    ...
    topokit.errors.ConstraintError: no Chromium found: install it (Debian: apt-get install chromium)
    or set TOPOKIT_CHROMIUM=/path/to/chromium
    """
    from atlas.viewer.app import Viewer
    from atlas.viewer.scene import DEFAULT_THRESHOLD
    from atlas.viewer.server import LOOPBACK
    from atlas.viewer.views import View, view_of

    view = obj if isinstance(obj, View) else view_of(obj)
    viewer = Viewer.start(LOOPBACK, 0, threshold=DEFAULT_THRESHOLD if threshold is None else threshold,
                          color_by=color_by, camera=camera, meshes=meshes, quiet=True, panel_px=0)
    try:
        viewer.show(view)
        return screenshot(viewer, path, width, height, timeout=timeout)
    finally:
        viewer.stop()
