"""The viewer in a real browser: headless Debian Chromium (software WebGL) opens the NET-46 view
served on a free loopback port; the client connects, the page and the scene hold the expected
objects, the page asks for nothing outside the loopback server, and the rendered PNG is not blank.

Expected counts come from the shipped matrix and the paper's region list, read here directly."""

import csv
import time
from importlib.resources import files

import numpy as np
import pytest

from atlas.viewer import gui, screenshot, server, views
from atlas.viewer.app import Viewer

pytestmark = [pytest.mark.browser, pytest.mark.timeout(300)]
CHROMIUM = screenshot.find_chromium()
WIDTH, HEIGHT = 640, 400


def _net46_expected():
    with (files("atlas") / "data" / "bt_snn" / "Circuit-46_regions.csv").open("r", newline="") as fh:
        regions = [r["acronym"] for r in csv.DictReader(fh)]
    with (files("atlas") / "data" / "oh2014_connectome.npz").open("rb") as fh, np.load(fh) as npz:
        acronyms = list(npz["acronyms"])
        idx = [acronyms.index(a) for a in regions]
        sub = npz["W_ipsi"][np.ix_(idx, idx)]
    np.fill_diagonal(sub, 0)
    return regions, int(np.count_nonzero(sub)), int((sub >= 0.05).sum())


@pytest.mark.skipif(CHROMIUM is None, reason="needs a system Chromium (Debian: apt-get install chromium)")
def test_net46_renders_in_headless_chromium(tmp_path):
    regions, n_edges, n_drawn = _net46_expected()
    viewer = Viewer(server.LOOPBACK, 0, quiet=True)
    port = viewer.server.get_port()
    requests = []
    try:
        gui.build_gui(viewer, initial="net46")
        with screenshot.headless_page(viewer.url, WIDTH, HEIGHT, on_request=requests.append) as page:
            client = screenshot.wait_for_client(viewer.server, timeout=60)
            # in the page: a WebGL canvas, and the panel's status line with the view's counts
            page.locator("canvas").first.wait_for(timeout=60_000)
            page.get_by_text(f"NET-46: {len(regions)} regions, {n_edges} edges, {n_drawn} drawn").wait_for(timeout=60_000)
            # on the server: the connected client's scene holds 46 regions and every drawn edge
            assert sorted(viewer.regions.acronym) == sorted(regions)
            assert viewer.handle("/regions/centroids").batched_positions.shape == (46, 3)
            assert viewer.handle("/edges/all").points.shape == (n_drawn, 2, 3)
            image = screenshot.settled_render(client, WIDTH, HEIGHT, timeout=120)
            # a click on the brain (left of the control panel) selects a region and fills the panel
            for x, y in ((200, 220), (150, 250), (250, 200), (120, 200)):
                page.mouse.click(x, y)
                for _ in range(40):
                    if viewer.selected is not None:
                        break
                    time.sleep(0.1)
                if viewer.selected is not None:
                    break
            assert viewer.selected is not None, "no click on the brain reached the server"
            page.get_by_text(viewer.selected.name).first.wait_for(timeout=30_000)
            page.get_by_text("in-strength").first.wait_for(timeout=30_000)
            page.screenshot(path=str(tmp_path / "page.png"))
    finally:
        viewer.stop()

    from PIL import Image

    Image.fromarray(image).save(tmp_path / "net46.png")
    assert image.shape == (HEIGHT, WIDTH, 3)
    # not blank: the brain covers a good part of the frame ...
    assert screenshot.content_fraction(image) > 0.05
    # ... and the coloured regions and edges are drawn, not only the grey outline
    saturation = image.max(axis=-1).astype(int) - image.min(axis=-1)
    assert (saturation > 60).mean() > 0.01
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
