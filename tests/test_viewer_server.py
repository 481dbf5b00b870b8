"""The viewer's server side without a browser: scene contents per view, interaction, lifecycle, CLI.

Expected counts come from the shipped matrix read with numpy, not from the viewer."""

import re
import signal
import socket
import subprocess
import sys
import threading
import time
from types import SimpleNamespace
from importlib.resources import files

import numpy as np
import pytest

from atlas.viewer import gui, scene, server, views
from atlas.viewer.app import Viewer
from brain_topokit.cli.main import main
from topokit.errors import ConstraintError, UnknownNameError


def _w_ipsi():
    with (files("atlas") / "data" / "oh2014_connectome.npz").open("rb") as fh, np.load(fh) as npz:
        return npz["W_ipsi"], list(npz["acronyms"])


def _drawable(nodes, threshold=scene.DEFAULT_THRESHOLD):
    """Off-diagonal cells >= threshold among these regions: what the viewer should draw."""
    w, acronyms = _w_ipsi()
    idx = [acronyms.index(a) for a in nodes]
    sub = w[np.ix_(idx, idx)].copy()
    np.fill_diagonal(sub, 0)
    return sub, int((sub >= threshold).sum())


@pytest.fixture(scope="module")
def viewer():
    v = Viewer(server.LOOPBACK, 0, quiet=True)
    yield v
    v.stop()


def test_net46_scene(viewer):
    view = views.preset("net46")
    viewer.show(view)
    _, expected = _drawable(view.nodes)
    assert viewer.handle("/regions/centroids").batched_positions.shape == (46, 3)
    assert viewer.handle("/edges/all").points.shape == (expected, 2, 3)
    counts = viewer.scene_counts()
    assert counts["regions"] == 46 and counts["segments_drawn"] == expected
    assert counts["region_meshes"] == 46
    assert counts["scene_nodes"] == 1 + 1 + 46 + 1  # outline, centroids, one mesh per region, edges


def test_whole_connectome_is_one_line_segments_object(viewer):
    viewer.show(views.connectome())
    _, expected = _drawable(views.connectome().nodes)
    edge_nodes = [n for n in viewer._nodes if n.startswith("/edges/")]
    assert edge_nodes == ["/edges/all"]
    assert viewer.handle("/edges/all").points.shape[0] == expected
    assert viewer.scene_counts()["scene_nodes"] == 1 + 1 + 213 + 1


def test_threshold_select_colour_and_visibility(viewer):
    view = views.preset("net46")
    viewer.show(view)
    sub, _ = _drawable(view.nodes)
    viewer.set_threshold(1.0)
    assert viewer.handle("/edges/all").points.shape[0] == int((sub >= 1.0).sum())
    viewer.set_threshold(scene.DEFAULT_THRESHOLD)

    i = view.nodes.index("MOp")
    picked = viewer.select("MOp")
    assert picked.name == "Primary motor area" and picked.role == "motor"
    assert picked.in_strength == pytest.approx(sub[:, i].sum())
    assert picked.out_strength == pytest.approx(sub[i].sum())
    assert picked.n_in == np.count_nonzero(sub[:, i]) and picked.n_out == np.count_nonzero(sub[i])
    touching = int((sub[i] >= 0.05).sum() + (sub[:, i] >= 0.05).sum())
    assert viewer.handle("/edges/selected").points.shape[0] == touching
    assert viewer.handle("/regions/label").text == "MOp"
    viewer.select(None)
    assert viewer.handle("/edges/selected") is None and viewer.handle("/regions/label") is None

    viewer.set_color_by("allen")
    np.testing.assert_array_equal(viewer.handle("/regions/centroids").batched_colors,
                                  scene.hex_to_rgb(viewer.regions.color_hex))
    assert tuple(viewer.handle("/regions/meshes/MOp").color) == tuple(
        scene.hex_to_rgb(viewer.regions.color_hex[viewer.regions.node == "MOp"])[0])
    viewer.set_color_by("role")
    viewer.set_visible(edges=False, meshes=False)
    assert not viewer.handle("/edges/all").visible
    assert not viewer.handle("/regions/meshes/MOp").visible
    viewer.set_visible(edges=True, meshes=True)
    assert viewer.handle("/edges/all").visible


def test_click_on_a_centroid_selects_its_region(viewer):
    viewer.show(views.preset("net46"))
    positions = scene.ccf_to_world(viewer.regions[["ap", "dv", "ml"]].to_numpy()).astype(float)
    gaps = np.linalg.norm(positions[:, None] - positions[None], axis=-1) + np.eye(len(positions)) * 1e9
    i = int(np.argmax(gaps.min(axis=1)))  # the region farthest from all others
    assert gaps[i].min() > 0.6
    origin = positions[i] + np.array([0.0, 0.0, 0.5])  # 0.5 mm above it, looking down at it
    viewer._clicked_sphere(SimpleNamespace(instance_index=None, ray_origin=tuple(origin),
                                           ray_direction=(0.0, 0.0, -1.0)))
    assert viewer.selected.node == viewer.view.nodes[i]
    viewer._clicked_sphere(SimpleNamespace(instance_index=3, ray_origin=None, ray_direction=None))
    assert viewer.selected.node == viewer.view.nodes[3]
    with pytest.raises(UnknownNameError, match="MOp"):
        viewer.select("MOpp")


def test_community_and_candidate_ranges():
    with pytest.raises(ConstraintError, match=r"must be in 1\.\.\d+ at height 0\.8, got 100000"):
        views.community(0.8, 100000)
    with pytest.raises(ConstraintError, match=r"rank must be in 1\.\.\d+, got 1000000"):
        views.candidate(10**6)


def test_bad_viewer_options_fail_before_a_server_starts():
    threads = threading.active_count()
    with pytest.raises(UnknownNameError, match="'dorsl'; did you mean 'dorsal'"):
        Viewer(server.LOOPBACK, 0, camera="dorsl", quiet=True)
    with pytest.raises(UnknownNameError, match="colouring"):
        Viewer(server.LOOPBACK, 0, color_by="colour", quiet=True)
    assert threading.active_count() == threads


def test_a_host_that_is_not_ours_is_named():
    with pytest.raises(ConstraintError, match=r"cannot listen on 'nonsense\.invalid'.*--host"):
        server.free_port("nonsense.invalid", 8080)


def test_gui_switches_views_and_searches(viewer):
    w = gui.build_gui(viewer, initial="net46")
    assert viewer.view.name == "NET-46" and "46 regions" in w["status"].content
    w["source"].value = "NET-31"
    assert viewer.view.n_nodes == 31
    w["search"].value = "primary motor"
    assert viewer.selected.node == "MOp" and "Primary motor area" in w["info"].content
    w["source"].value = "NET-49"   # a new view clears the region panel with the selection
    assert viewer.selected is None and w["info"].content == "Click a region, or search for one."
    w["source"].value = "NET-Rand"
    assert w["seed"].visible and viewer.view.name.startswith("NET-Rand")
    part = views.community_cut(0.8)  # memberships at the slider's height, for any view
    expected = tuple(k + 1 for k, members in enumerate(part.node_sets)
                     if views.connectome_graph().index("MOp") in set(members.tolist()))
    assert viewer.select("MOp").clusters == expected and expected


def test_busy_port_moves_to_the_next_free_one():
    with socket.socket() as busy:
        busy.bind((server.LOOPBACK, 0))
        busy.listen()
        taken = busy.getsockname()[1]
        v = Viewer(server.LOOPBACK, taken, quiet=True)
        try:
            assert v.server.get_port() != taken
            assert v.url.startswith("http://127.0.0.1:")
        finally:
            v.stop()
        with pytest.raises(ConstraintError, match="in use"):
            server.free_port(server.LOOPBACK, taken, tries=1)


def test_stopped_server_refuses_connections():
    v = Viewer(server.LOOPBACK, 0, quiet=True)
    port = v.server.get_port()
    with socket.create_connection((server.LOOPBACK, port), timeout=5):
        pass
    v.stop()
    with pytest.raises(OSError):
        socket.create_connection((server.LOOPBACK, port), timeout=2).close()


def test_loopback_detection():
    assert server.is_loopback("127.0.0.1") and server.is_loopback("localhost") and server.is_loopback("::1")
    assert not server.is_loopback("0.0.0.0") and not server.is_loopback("192.168.1.4")
    with pytest.raises(ConstraintError, match="port must be a whole number >= 0 and <= 65535, got 70000"):
        server.free_port(port=70000)


def test_cli_rejects_bad_input_before_serving(tmp_path, capsys):
    bad = tmp_path / "bad.csv"
    bad.write_text("source,target,weight\nneuron1,neuron2,0.5\n")
    assert main(["view", str(bad), "--port", "0"]) == 2
    assert "neuron1" in capsys.readouterr().err
    with pytest.raises(SystemExit):
        main(["view", "--size", "big", "--screenshot", str(tmp_path / "x.png")])


def test_topokit_view_serves_until_ctrl_c():
    proc = subprocess.Popen([sys.executable, "-m", "brain_topokit.cli.main", "view", "--preset", "net46", "--port", "0"],
                            stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True)
    try:
        url = None
        deadline = time.monotonic() + 90
        while url is None and time.monotonic() < deadline:
            line = proc.stdout.readline()
            found = re.search(r"at (http://127\.0\.0\.1:(\d+)/)", line)
            url = found and found.group(1)
        assert url, "topokit view printed no loopback URL"
        port = int(url.rsplit(":", 1)[1].strip("/"))
        socket.create_connection((server.LOOPBACK, port), timeout=5).close()
        proc.send_signal(signal.SIGINT)
        out, _ = proc.communicate(timeout=30)
        assert proc.returncode == 0 and "stopped" in out
        with pytest.raises(OSError):
            socket.create_connection((server.LOOPBACK, port), timeout=2).close()
    finally:
        if proc.poll() is None:
            proc.kill()
