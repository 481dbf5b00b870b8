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
    v = Viewer.start(server.LOOPBACK, 0, quiet=True)
    yield v
    v.stop()


def test_net46_scene(viewer):
    view = views.preset("net46")
    viewer.show(view)
    _, expected = _drawable(view.nodes)
    assert viewer.handle("/regions/centroids").batched_positions.shape == (46, 3)
    assert viewer.handle("/edges/all").points.shape == (expected, 2, 3)
    assert viewer.handle("/edges/all_arrows").batched_positions.shape == (expected, 3)
    counts = viewer.scene_counts()
    assert counts["regions"] == 46 and counts["segments_drawn"] == expected
    labels = sorted(viewer.handle(f"/regions/labels/{n}").text for n in view.nodes)
    assert labels == sorted(view.nodes)  # every region of a small view is named
    # outline, centroids, one merged mesh, a label per region, edges, arrowheads
    assert counts["scene_nodes"] == 1 + 1 + 1 + 46 + 1 + 1


def test_whole_connectome_is_a_handful_of_scene_nodes(viewer):
    viewer.show(views.connectome())
    _, expected = _drawable(views.connectome().nodes)
    assert sorted(viewer._nodes) == ["/brain", "/edges/all", "/edges/all_arrows", "/regions/centroids", "/regions/meshes"]
    assert viewer.handle("/edges/all").points.shape[0] == expected
    # the merged mesh holds every region, at a lower level of detail than a small view's
    assert set(viewer._meshes.face_region) == set(range(213))
    assert viewer.scene_counts()["mesh_faces"] < 0.5 * sum(len(m.faces) for m in map(_mesh, views.connectome().nodes))
    # no invented signs: every edge colour is on the strength map, none teal or magenta
    colors = {tuple(c) for c in viewer.edges.colors}
    assert not colors & {scene.SIGN_COLORS[1], scene.SIGN_COLORS[-1]}
    assert tuple(scene.STRENGTH_MAP[-1]) in colors


def _mesh(acronym):
    from atlas import region_mesh
    return region_mesh(acronym)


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
    top = np.argsort(-sub[i])[:5]
    assert picked.top_targets == tuple((view.nodes[j], pytest.approx(sub[i, j])) for j in top)
    assert picked.top_sources[0] == (view.nodes[int(np.argmax(sub[:, i]))], pytest.approx(sub[:, i].max()))
    # focus: the other edges dimmed, MOp's out- and in-edges drawn on top in two colours
    assert (viewer.handle("/edges/all").colors == scene.srgb_to_linear(scene.DIM_COLOR)).all()
    focus = viewer.handle("/edges/selected")
    out, into = int((sub[i] >= 0.05).sum()), int((sub[:, i] >= 0.05).sum())
    assert focus.points.shape[0] == out + into
    seen = [tuple(c) for c in focus.colors[:, 0]]
    assert seen.count(tuple(scene.srgb_to_linear(scene.FOCUS_COLORS["out"]))) == out
    assert seen.count(tuple(scene.srgb_to_linear(scene.FOCUS_COLORS["in"]))) == into
    viewer.select(None)
    assert viewer.handle("/edges/selected") is None
    assert len(set(map(tuple, viewer.handle("/edges/all").colors[:, 0]))) > 3  # back to the strength colours

    viewer.set_color_by("allen")
    np.testing.assert_array_equal(viewer.handle("/regions/centroids").batched_colors,
                                  scene.hex_to_rgb(viewer.regions.color_hex))
    viewer.set_color_by("role")
    viewer.set_visible(edges=False, meshes=False)
    assert not viewer.handle("/edges/all").visible and not viewer.handle("/edges/all_arrows").visible
    assert not viewer.handle("/regions/meshes").visible
    viewer.set_visible(edges=True, meshes=True)
    assert viewer.handle("/edges/all").visible


def test_region_mesh_glb_is_translucent_with_region_colours(viewer):
    import json
    import struct

    viewer.show(views.preset("net31"))
    colors = scene.region_colors(viewer.regions, "role")
    glb = viewer._meshes.glb(colors)
    doc = json.loads(glb[20:20 + struct.unpack_from("<I", glb, 12)[0]])
    assert doc["materials"][0]["alphaMode"] == "BLEND"
    assert doc["materials"][0]["pbrMetallicRoughness"]["baseColorFactor"][3] == pytest.approx(0.45)
    assert struct.unpack_from("<I", glb, 8)[0] == len(glb)  # the header's length is the file's


def test_click_on_a_centroid_or_a_mesh_selects_its_region(viewer):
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
    # a ray from above MOp (on the dorsal surface) straight down meets MOp's mesh first
    mop = positions[viewer.view.nodes.index("MOp")]
    viewer._clicked_mesh(SimpleNamespace(ray_origin=tuple(mop + (0, 0, 10)), ray_direction=(0.0, 0.0, -1.0)))
    assert viewer.selected.node == "MOp"
    with pytest.raises(UnknownNameError, match="MOpp"):
        viewer.select("MOpp")


def test_community_and_candidate_ranges():
    with pytest.raises(ConstraintError, match=r"must be in 1\.\.\d+ at height 0\.8, got 100000"):
        views.community(0.8, 100000)
    with pytest.raises(ConstraintError, match=r"rank must be in 1\.\.\d+, got 1000000"):
        views.candidate(10**6)


def test_bad_viewer_options_fail_before_a_server_starts():
    threads = threading.active_count()
    with pytest.raises(UnknownNameError, match="'dorsl'; did you mean 'dorsal'"):
        Viewer.start(server.LOOPBACK, 0, camera="dorsl", quiet=True)
    with pytest.raises(UnknownNameError, match="colouring"):
        Viewer.start(server.LOOPBACK, 0, color_by="colour", quiet=True)
    with pytest.raises(ConstraintError, match="threshold must be a number >= 0, got -1"):
        Viewer.start(server.LOOPBACK, 0, threshold=-1, quiet=True)
    assert threading.active_count() == threads


def test_a_host_that_is_not_ours_is_named():
    with pytest.raises(ConstraintError, match=r"cannot listen on 'nonsense\.invalid'.*--host"):
        server.free_port("nonsense.invalid", 8080)


def test_gui_switches_views_and_searches(viewer):
    w = gui.build_gui(viewer, initial="net46")
    assert viewer.view.name == "NET-46" and "46 regions" in w["status"].content
    assert "signs: 70% excitatory, assigned at random" in w["legend"].content
    w["source"].value = "NET-31"
    assert viewer.view.n_nodes == 31
    w["search"].value = "primary motor"
    assert viewer.selected.node == "MOp" and "Primary motor area" in w["info"].content
    assert "top targets: " in w["info"].content and "out of MOp" in w["legend"].content
    w["source"].value = "NET-49"   # a new view clears the region panel with the selection
    assert viewer.selected is None and w["info"].content == gui.PROMPT
    w["source"].value = "NET-Rand"
    assert w["seed"].visible and viewer.view.name.startswith("NET-Rand")
    part = views.community_cut(0.8)  # memberships at the slider's height, for any view
    expected = tuple(k + 1 for k, members in enumerate(part.node_sets)
                     if views.connectome_graph().index("MOp") in set(members.tolist()))
    assert viewer.select("MOp").clusters == expected and expected


def test_gui_threshold_status_and_legend_follow_the_data(viewer):
    w = gui.build_gui(viewer, initial="connectome")
    sub, _ = _drawable(views.connectome().nodes)
    # the slider spans the data on a log scale, up to the strongest edge (20.4), not a fixed 2.0
    assert w["log_threshold"].max >= np.log10(sub.max()) > w["log_threshold"].max - 0.1
    assert "strength (log scale; the data has no signs)" in w["legend"].content
    assert f"{sub.max():.3g}" in w["legend"].content
    for value in (0.5, 0.0, 0.05):
        w["threshold"].value = value
        assert viewer.threshold == value
        assert f"16864 edges, {int((sub >= value).sum() - (value == 0) * (sub == 0).sum())} drawn" in w["status"].content
    w["log_threshold"].value = 0.0  # 10^0 = 1
    assert viewer.threshold == 1.0 and f"{int((sub >= 1).sum())} drawn at >= 1" in w["status"].content
    assert w["threshold"].value == 1.0


def test_gui_offers_the_threshold_that_shows_a_community(viewer):
    w = gui.build_gui(viewer, initial="connectome")
    w["threshold"].value = 0.05
    w["source"].value = gui.LABELS["community"]
    w["community"].value = 2
    weights = viewer.view.weights
    assert viewer.view.n_edges == 112 and (weights < 0.05).all()  # the community: 0 drawn at 0.05
    assert "**0 of 112 edges pass the threshold 0.05**" in w["status"].content and w["reveal"].visible
    offered = float(re.search(r"threshold ([\d.e-]+)\)", w["reveal"].label).group(1))
    assert 0 < offered <= weights.max() and offered > 0.9 * weights.max()
    # drawn over the greyed connectome
    _, context = _drawable(views.connectome().nodes)
    assert viewer.handle("/edges/context").points.shape[0] == context
    w["threshold"].value = offered
    assert not w["reveal"].visible and viewer.edges.n_segments >= 1


def test_gui_saves_and_restores_a_view(viewer):
    import json

    w = gui.build_gui(viewer, initial="net46")
    w["source"].value = gui.LABELS["community"]
    w["community"].value = 3
    w["color_by"].value = "division"
    w["threshold"].value = 0.01
    w["edges"].value = False
    viewer.select(viewer.view.nodes[0])
    saved = json.loads(json.dumps(gui.view_state(viewer, w)))  # it survives a JSON file
    name, node = viewer.view.name, viewer.selected.node
    w["source"].value, w["threshold"].value, w["color_by"].value, w["edges"].value = "NET-31", 0.2, "role", True
    gui.restore_view(viewer, w, saved)
    assert (viewer.view.name, viewer.selected.node, viewer.threshold, viewer.color_by) == (name, node, 0.01, "division")
    assert not viewer.show_edges and not viewer.handle("/edges/all").visible


def test_busy_port_moves_to_the_next_free_one():
    with socket.socket() as busy:
        busy.bind((server.LOOPBACK, 0))
        busy.listen()
        taken = busy.getsockname()[1]
        v = Viewer.start(server.LOOPBACK, taken, quiet=True)
        try:
            assert v.server.get_port() != taken
            assert v.url.startswith("http://127.0.0.1:")
        finally:
            v.stop()
        with pytest.raises(ConstraintError, match="in use"):
            server.free_port(server.LOOPBACK, taken, tries=1)


def test_stopped_server_refuses_connections():
    v = Viewer.start(server.LOOPBACK, 0, quiet=True)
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


@pytest.mark.parametrize("args, message", [
    (["--height", "1.5"], "cut height must be a number >= 0 and <= 1, got 1.5"),
    (["--height", "-0.02"], "cut height must be a number >= 0 and <= 1"),
    (["--threshold", "-1", "--screenshot", "x.png"], "threshold must be a number >= 0, got -1.0"),
    (["FILE", "--preset", "net46"], "give a graph file or --preset, not both"),
    (["BAD"], "3 nodes are not an Allen region acronym: 'neuron1', 'MOpp' (did you mean 'MOp'"),
])
def test_cli_rejects_bad_input_before_serving(tmp_path, capsys, args, message):
    good, bad = tmp_path / "good.csv", tmp_path / "bad.csv"
    good.write_text("source,target,weight\nMOp,SSp-bfd,0.5\n")
    bad.write_text("source,target,weight\nneuron1,MOp,0.5\nMOpp,VISP,0.2\nMOp,VISp,0.1\n")
    args = [{"FILE": str(good), "BAD": str(bad), "x.png": str(tmp_path / "x.png")}.get(a, a) for a in args]
    threads = threading.active_count()
    assert main(["view", *args, "--port", "0"]) == 2
    err = capsys.readouterr().err
    assert err.startswith("topokit view: error: ") and message in err and err.count("\n") == 1
    assert threading.active_count() == threads  # no server was started
    assert not (tmp_path / "x.png").exists()


def test_cli_help_documents_left_hemisphere_acronyms(capsys):
    with pytest.raises(SystemExit):
        main(["view", "--help"])
    assert "X_L for the left hemisphere (e.g. MOp_L)" in " ".join(capsys.readouterr().out.split())


def test_cli_bad_size():
    with pytest.raises(SystemExit):
        main(["view", "--size", "big", "--screenshot", "x.png"])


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
