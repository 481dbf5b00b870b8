"""The viewer in a real browser: headless Debian Chromium (software WebGL) opens ``topokit view``'s
per-tab server on a free loopback port. The rendered scene shows edge-coloured pixels exactly while
edges are on, a click at the screen position of a known region's centroid selects that region,
hovering outlines nothing, the legend and status line are on the page, two tabs keep separate
selections and views, a link made in one tab opens another at its view and camera, and the page
asks for nothing outside the loopback server.

Expected counts come from the shipped matrix, read here directly."""

import time
from importlib.resources import files

import numpy as np
import pytest

from atlas.viewer import gui, scene, screenshot, server
from atlas.viewer.app import PANEL_PX

pytestmark = [pytest.mark.browser, pytest.mark.timeout(420)]
CHROMIUM = screenshot.find_chromium()
WIDTH, HEIGHT = 960, 600


def _connectome_drawn(threshold=scene.DEFAULT_THRESHOLD) -> int:
    with (files("atlas") / "data" / "oh2014_connectome.npz").open("rb") as fh, np.load(fh) as npz:
        w = npz["W_ipsi"].copy()
    np.fill_diagonal(w, 0)
    return int((w >= threshold).sum())


def _wait(condition, timeout=60.0, what="condition"):
    deadline = time.monotonic() + timeout
    while time.monotonic() < deadline:
        value = condition()
        if value:
            return value
        time.sleep(0.1)
    raise AssertionError(f"timed out waiting for {what}")


def _screen(camera, point):
    """Pixel (x, y) of a world point in the client's camera (pinhole, vertical fov)."""
    position, look_at, up = (np.asarray(v, dtype=float) for v in (camera.position, camera.look_at, camera.up_direction))
    forward = (look_at - position) / np.linalg.norm(look_at - position)
    right = np.cross(forward, up)
    right /= np.linalg.norm(right)
    true_up = np.cross(right, forward)
    d = np.asarray(point, dtype=float) - position
    tan = np.tan(camera.fov / 2)
    x = (d @ right) / ((d @ forward) * tan * camera.aspect)
    y = (d @ true_up) / ((d @ forward) * tan)
    return (x + 1) / 2 * camera.image_width, (1 - y) / 2 * camera.image_height


def _edge_pixels(image) -> float:
    """Share of saturated pixels: with meshes and centroids hidden only edges are coloured (the
    outline is grey)."""
    saturation = image.max(axis=-1).astype(int) - image.min(axis=-1)
    return float((saturation > 40).mean())


def _scene_on_page(page) -> np.ndarray:
    """The page's pixels left of the panel and above viser's axes gizmo, int."""
    import io

    from PIL import Image

    return np.asarray(Image.open(io.BytesIO(page.screenshot())).convert("RGB"))[:-100, :-PANEL_PX].astype(int)


def _hues(image) -> tuple[float, float]:
    """Shares of teal-ish and of magenta-ish pixels."""
    r, g, b = np.moveaxis(image.astype(int), -1, 0)
    return float(((g > r + 40) & (b > r + 40)).mean()), float(((r > g + 60) & (b > g + 30)).mean())


@pytest.mark.skipif(CHROMIUM is None, reason="needs a system Chromium (Debian: apt-get install chromium)")
def test_connectome_in_two_tabs(tmp_path):
    viser_server = server.start_server(server.LOOPBACK, 0, quiet=True)
    port = viser_server.get_port()
    tabs = gui.serve_tabs(viser_server, {"camera": "dorsal", "meshes": False}, initial="connectome")
    requests = []
    try:
        with screenshot.headless_page(f"http://127.0.0.1:{port}/", WIDTH, HEIGHT, on_request=requests.append) as page:
            first = _wait(lambda: next(iter(tabs.values()), None), what="the first tab's viewer")
            client = first.client
            page.get_by_text(f"connectome: 213 regions, 16864 edges, {_connectome_drawn()} drawn").wait_for(timeout=90_000)
            page.get_by_text("strength (log scale; the data has no signs)").wait_for(timeout=30_000)  # the legend
            page.get_by_text("Regions by division").wait_for(timeout=30_000)  # Allen's anatomy, not the roles
            first.set_visible(centroids=False)
            with_edges = screenshot.settled_render(client, 480, 300, timeout=180)
            first.set_visible(edges=False)
            without_edges = screenshot.settled_render(client, 480, 300, timeout=180)
            assert _edge_pixels(with_edges) > 0.005 > 0.0005 > _edge_pixels(without_edges)
            assert _hues(with_edges)[1] < 0.0002  # no magenta: the tracer data has no inhibitory edges
            first.set_visible(centroids=True, edges=True)

            # click the centroid farthest (on screen) from every other, left of the panel
            _wait(lambda: client.camera.image_width, what="the tab's camera size")
            first.set_camera("dorsal")
            time.sleep(1.0)
            pixels = np.array([_screen(client.camera, p) for p in first._positions])
            gaps = np.linalg.norm(pixels[:, None] - pixels[None], axis=-1) + np.eye(len(pixels)) * 1e9
            usable = (pixels[:, 0] > 20) & (pixels[:, 0] < WIDTH - PANEL_PX) & (pixels[:, 1] > 20) \
                & (pixels[:, 1] < HEIGHT - 20)
            target = int(np.argmax(np.where(usable, gaps.min(axis=1), -1)))
            assert gaps[target].min() > 8, "no centroid stands clear of the others on screen"
            page.mouse.click(*pixels[target])
            node = first.view.nodes[target]
            _wait(lambda: first.selected is not None, 60, "the click to reach the server")
            assert first.selected.node == node
            page.get_by_text(first.selected.name).first.wait_for(timeout=30_000)
            page.get_by_text(f"out of {node}").wait_for(timeout=30_000)  # the legend follows the focus
            page.screenshot(path=str(tmp_path / "tab1.png"))

            # hovering a region changes nothing on screen (viser outlined the merged mesh of every region
            # in yellow: a quarter of the scene's pixels changed)
            first.set_visible(meshes=True)
            page.mouse.move(5, HEIGHT - 5)
            time.sleep(2.0)
            away = _scene_on_page(page)
            page.mouse.move(*pixels[target])
            time.sleep(2.0)
            changed = float((np.abs(_scene_on_page(page) - away).max(axis=-1) > 40).mean())
            assert changed < 0.002, f"hovering changed {changed:.1%} of the scene"

            # a second tab has its own viewer: nothing selected, and its view switch stays there
            second_page = page.context.browser.new_page(viewport={"width": WIDTH, "height": HEIGHT})
            second_page.goto(f"http://127.0.0.1:{port}/")
            second = _wait(lambda: next((v for v in tabs.values() if v is not first and v.view), None), 120,
                           "the second tab's viewer")
            second_page.get_by_text("connectome: 213 regions").wait_for(timeout=90_000)
            assert second.selected is None and first.selected.node == node
            second.select("MOp")
            assert first.selected.node == node
            second_page.get_by_text("Primary motor area").first.wait_for(timeout=30_000)
            assert page.get_by_text("Primary motor area").count() == 0 or node == "MOp"
    finally:
        viser_server.stop()
    # the page talked to the loopback server only
    assert requests and any(u.startswith(f"ws://127.0.0.1:{port}") for u in requests)
    outside = {u for u in requests if not u.startswith((f"http://127.0.0.1:{port}/", f"ws://127.0.0.1:{port}",
                                                         "data:", "blob:"))}
    assert not outside, sorted(outside)[:5]


@pytest.mark.skipif(CHROMIUM is None, reason="needs a system Chromium (Debian: apt-get install chromium)")
def test_topokit_view_screenshot_writes_a_png(tmp_path, capsys):
    from PIL import Image

    from brain_topokit.cli.main import main

    out = tmp_path / "authors.png"
    assert main(["view", "--preset", "net46-authors", "--camera", "dorsal", "--no-meshes",
                 "--screenshot", str(out), "--size", "480x300"]) == 0
    assert "720 edges" in capsys.readouterr().out
    image = np.asarray(Image.open(out).convert("RGB"))
    assert image.shape == (300, 480, 3)
    assert screenshot.content_fraction(image) > 0.05
    # teal and magenta edges (the authors' signs) are on the picture, blended lighter by the outline
    teal, magenta = _hues(image)
    assert teal > 0.002 and magenta > 0.001


@pytest.mark.skipif(CHROMIUM is None, reason="needs a system Chromium (Debian: apt-get install chromium)")
def test_a_link_restores_the_view_and_the_panel_exports_a_png(tmp_path):
    from PIL import Image

    from atlas.viewer import share

    viser_server = server.start_server(server.LOOPBACK, 0, quiet=True)
    port = viser_server.get_port()
    tabs = gui.serve_tabs(viser_server, {"meshes": False}, initial="connectome")
    camera = {"position": (3.0, -20.0, 12.0), "look_at": (0.5, 0.0, 0.0), "up": (0.0, 0.0, 1.0), "fov": 0.6}
    query = share.to_query({"source": "net46", "threshold": 0.2, "selected": "MOp", "hidden": ["AUDp"],
                            "hemisphere": "right", "color_by": "division", "camera": camera})
    try:
        with screenshot.headless_page(f"http://127.0.0.1:{port}/?{query}", WIDTH, HEIGHT) as page:
            tab = _wait(lambda: next((v for v in tabs.values() if v.selected), None), 120, "the link's view")
            assert (tab.view.name, tab.threshold, tab.color_by, tab.hidden, tab.hemisphere) == \
                ("NET-46", 0.2, "division", {"AUDp"}, "right")
            assert tab.selected.node == "MOp"
            page.get_by_text("NET-46: 46 regions").wait_for(timeout=90_000)
            _wait(lambda: np.allclose(tab.client.camera.position, camera["position"], atol=1e-3), 120, "the link's camera")
            np.testing.assert_allclose(tab.client.camera.look_at, camera["look_at"], atol=1e-3)
            _wait(lambda: abs(tab.client.camera.fov - camera["fov"]) < 1e-3, 60, "the link's field of view")
            # the region tree: a division's folder, then a region's checkbox hides it
            page.get_by_text("Regions", exact=True).click()
            page.get_by_text("Isocortex (", exact=False).first.click()
            for _ in range(6):  # on a loaded machine a click can land while the folder still unfolds: click again
                page.get_by_text("MOs", exact=True).first.click()
                try:
                    _wait(lambda: "MOs" in tab.hidden, 20, "the unticked region to be hidden")
                    break
                except AssertionError:
                    continue
            assert tab.hidden == {"AUDp", "MOs"}, tab.hidden
            # the panel's link puts the current view in the address bar
            page.get_by_text("Save", exact=True).click()
            # (page.url is Playwright's cache, updated only while it handles events: ask the page). On a
            # loaded machine a click can land while the folder still unfolds, so click again until handled.
            def linked() -> bool:
                return "MOs" in page.evaluate("location.search")

            for _ in range(8):
                page.get_by_text("Link to this view").click()
                try:
                    _wait(linked, 15, "the address bar to hold the new link")
                    break
                except AssertionError:
                    continue
            assert linked(), "the panel's link never reached the address bar"
            link = share.from_query(page.evaluate("location.search"))
            assert link["hidden"] == ["AUDp", "MOs"]
            # the link opens another tab at the same view and camera, as a person would open it
            seen = tab.client.camera
            other = page.context.browser.new_page(viewport={"width": WIDTH, "height": HEIGHT})
            other.goto(f"http://127.0.0.1:{port}/{page.evaluate('location.search')}")
            copy = _wait(lambda: next((v for v in tabs.values() if v is not tab and v.selected), None), 120,
                         "the tab opened from the panel's link")
            assert (copy.view.name, copy.hidden, copy.selected.node) == ("NET-46", {"AUDp", "MOs"}, "MOp")
            _wait(lambda: np.allclose(copy.client.camera.position, seen.position, atol=1e-3), 120, "the copied camera")
            for attr in ("look_at", "up_direction", "fov"):
                np.testing.assert_allclose(getattr(copy.client.camera, attr), getattr(seen, attr), atol=1e-3)
            other.close()
            with page.expect_download(timeout=120_000) as download:
                page.get_by_text("PNG of the scene").click()
            path = tmp_path / "export.png"
            download.value.save_as(path)
            image = np.asarray(Image.open(path).convert("RGB"))
            assert 0.01 < screenshot.content_fraction(image) < 0.9  # the scene, on the white background
    finally:
        viser_server.stop()


@pytest.mark.skipif(CHROMIUM is None, reason="needs a system Chromium (Debian: apt-get install chromium)")
def test_standalone_html_draws_the_scene_without_a_server(tmp_path):
    import io

    from PIL import Image

    from atlas.viewer import export, views

    path = export.export_html(views.preset("net46-authors"), tmp_path / "authors.html", meshes=False, camera="dorsal")
    requests = []
    with screenshot.headless_page(path.as_uri(), 480, 300, on_request=requests.append) as page:
        page.wait_for_selector("canvas", timeout=120_000)
        page.get_by_text("Regions by role").wait_for(timeout=30_000)  # the legend is on the page
        page.get_by_text("fainter = weaker").wait_for(timeout=30_000)
        teal = magenta = 0.0
        for _ in range(30):  # until the edges are drawn
            image = np.asarray(Image.open(io.BytesIO(page.screenshot())).convert("RGB"))
            teal, magenta = _hues(image)
            if teal > 0.002 and magenta > 0.001:
                break
            time.sleep(2)
    assert teal > 0.002 and magenta > 0.001  # the authors' signed edges, from the file alone
    assert all(u.startswith(("file:", "data:", "blob:")) for u in requests), sorted(requests)[:5]
