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

import numpy as np
import pytest

import topokit
from topokit.errors import ConstraintError, InvalidGraphError, UnknownNameError

from atlas.viewer import gui, scene, server, views
from atlas.viewer.app import Viewer
from brain_topokit.cli.main import main
from tests.support import data


def _drawable(nodes, threshold=scene.DEFAULT_THRESHOLD):
    """Off-diagonal cells >= threshold among these regions: what the viewer should draw."""
    w, acronyms = data.oh2014_ipsi()
    idx = [acronyms.index(a) for a in nodes]
    sub = w[np.ix_(idx, idx)].copy()
    np.fill_diagonal(sub, 0)
    return sub, int((sub >= threshold).sum())


def _click(origin, direction):
    """A scene click as viser reports it: the ray through the clicked pixel."""
    return SimpleNamespace(ray_origin=tuple(float(x) for x in origin), ray_direction=tuple(direction))


@pytest.fixture(scope="module")
def viewer():
    v = Viewer.start(server.LOOPBACK, 0, quiet=True)
    yield v
    v.stop()


def test_drawn_summary_before_any_view_is_a_clear_error():
    v = Viewer.start(server.LOOPBACK, 0, quiet=True)
    try:
        with pytest.raises(ConstraintError, match="no view is shown yet"):
            v.drawn_summary()
    finally:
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
    # light, outline, centroids, one merged mesh, a label per region, edges, arrowheads
    assert counts["scene_nodes"] == 1 + 1 + 1 + 1 + 46 + 1 + 1


def test_whole_connectome_is_a_handful_of_scene_nodes(viewer):
    viewer.show(views.connectome())
    _, expected = _drawable(views.connectome().nodes)
    assert sorted(viewer._nodes) == ["/brain", "/edges/all", "/edges/all_arrows", "/light", "/regions/centroids",
                                   "/regions/meshes"]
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
    viewer._clicked(_click(origin, (0.0, 0.0, -1.0)))
    assert viewer.selected.node == viewer.view.nodes[i]
    # a ray from above MOp (on the dorsal surface) straight down meets MOp's mesh first
    mop = positions[viewer.view.nodes.index("MOp")]
    viewer.set_visible(centroids=False)  # spheres hidden: only the meshes are picked
    viewer._clicked(_click(mop + (0, 0, 10), (0.0, 0.0, -1.0)))
    assert viewer.selected.node == "MOp"
    viewer._clicked(_click(mop + (0, 0, 10), (0.0, 0.0, 1.0)))  # a ray into the sky: the selection stays
    assert viewer.selected.node == "MOp"
    viewer.set_visible(centroids=True)
    # no scene node is clickable: viser would outline the whole merged mesh of every region on hover
    assert not any(handle._impl.click_cb for handle in viewer._nodes.values())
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
    assert w["info"].content.endswith("(of the shipped connectome at h=0.8)")


def test_the_connectome_opens_in_allen_divisions_and_layered_views_in_their_roles():
    v = Viewer.start(server.LOOPBACK, 0, quiet=True)
    try:
        w = gui.build_gui(v, initial="connectome")
        assert v.color_by == w["color_by"].value == "division" and "Regions by division" in w["legend"].content
        w["source"].value = "NET-46"  # the network layers of Wang et al.
        assert v.color_by == w["color_by"].value == "role"
        w["color_by"].value = "allen"  # a colouring chosen holds for the views that follow
        w["source"].value = gui.LABELS["connectome"]
        assert v.color_by == "allen"
    finally:
        v.stop()


def test_a_graph_files_region_panel_lists_its_own_link_communities(tmp_path):
    import topokit

    nodes = ["MOp", "MOs", "SSp-ul", "CP", "GPe"]
    w = np.zeros((5, 5))
    for a, b in [(0, 1), (1, 0), (1, 2), (2, 0), (3, 4), (4, 3), (0, 3)]:
        w[a, b] = 1.0
    path = tmp_path / "mine.csv"
    topokit.write_matrix_csv(topokit.from_numpy(w, nodes=nodes), path)
    tiny = tmp_path / "tiny.csv"
    topokit.write_matrix_csv(topokit.from_numpy(np.array([[0, 1.0], [0, 0]]), nodes=["MOp", "MOs"]), tiny)
    v = Viewer.start(server.LOOPBACK, 0, quiet=True)
    try:
        panel = gui.build_gui(v, initial="file", path=path)
        part = topokit.link_communities(v.view.graph).cut(0.8)
        expected = tuple(k + 1 for k, members in enumerate(part.node_sets) if 3 in set(members.tolist()))
        assert v.select("CP").clusters == expected and expected  # this graph's communities, not the connectome's
        assert panel["info"].content.endswith("(of mine.csv itself at h=0.8)")
        panel = gui.build_gui(v, initial="file", path=tiny)
        assert v.select("MOp").clusters == ()
        assert panel["info"].content.endswith("(tiny.csv has too few links for link communities)")
    finally:
        v.stop()


def test_gui_visibility_checkboxes_and_set_visible_agree(viewer):
    w = gui.build_gui(viewer, initial="net46")
    told = []
    viewer.on_change(lambda v: told.append((v.show_meshes, v.show_centroids, v.show_edges)))
    viewer.set_visible(edges=False, centroids=False)  # from Python: the panel follows
    assert (w["edges"].value, w["centroids"].value, w["meshes"].value) == (False, False, viewer.show_meshes)
    assert told and told[-1][1:] == (False, False)
    w["edges"].value = True  # from the panel: the viewer follows
    assert viewer.show_edges and not viewer.show_centroids
    assert all(h.visible for name, h in viewer._nodes.items() if name.startswith("/edges/"))


def test_gui_threshold_status_and_legend_follow_the_data(viewer):
    w = gui.build_gui(viewer, initial="connectome")
    sub, _ = _drawable(views.connectome().nodes)
    # the slider spans the data on a log scale, up to the strongest edge (20.4), not a fixed 2.0
    assert w["log_threshold"].max >= np.log10(sub.max()) > w["log_threshold"].max - 0.1
    assert "strength (log scale; the data has no signs)" in w["legend"].content
    w["color_by"].value = "role"
    assert "network roles of Wang et al. 2024" in w["legend"].content and "not anatomy" in w["legend"].content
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
    assert re.search(r"\*\*0 of the 1\d\d edges between the regions shown pass the threshold 0\.05\*\*", w["status"].content)
    assert w["reveal"].visible
    offered = float(re.search(r"threshold ([\d.e-]+)\)", w["reveal"].label).group(1))
    assert 0 < offered <= weights.max() and offered > 0.9 * weights.max()
    # drawn over the greyed connectome
    _, context = _drawable(views.connectome().nodes)
    assert viewer.handle("/edges/context").points.shape[0] == context
    w["threshold"].value = offered
    assert not w["reveal"].visible and viewer.edges.n_segments >= 1


def test_a_hemisphere_without_regions_is_not_blamed_on_the_threshold(viewer):
    """The shipped connectome has right-hemisphere regions only: hemisphere = left leaves no edge at any
    threshold, so the panel says what hides them and offers no lower threshold."""
    w = gui.build_gui(viewer, initial="connectome")
    viewer.set_hidden(hemisphere="left")
    try:
        w["threshold"].value = 0.05  # any change refreshes the panel
        assert "No edge joins two regions shown** (hemisphere: left" in w["status"].content
        assert "pass the threshold" not in w["status"].content and not w["reveal"].visible
        assert viewer.drawn_summary()["joining_shown"] == 0
    finally:
        viewer.set_hidden(hemisphere="both")  # the module's viewer is shared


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


# -- hiding regions, hemispheres, the region tree ---------------------------------------------------
def _mesh_faces(acronym, coarse=False):
    from atlas.viewer.app import _world_mesh
    return len(_world_mesh(acronym, "right", coarse)[1])


def test_hidden_regions_lose_their_sphere_mesh_label_and_edges(viewer):
    viewer.set_threshold(scene.DEFAULT_THRESHOLD)  # the module's viewer is shared
    view = views.preset("net46")
    viewer.show(view)
    hide = {"MOp", "AUDp"}
    viewer.select("MOp")
    viewer.set_hidden(hide)
    assert viewer.selected is None  # a hidden selection is cleared
    keep = [n for n in view.nodes if n not in hide]
    sub, expected = _drawable(keep)  # the matrix among the regions still shown
    assert viewer.handle("/edges/all").points.shape[0] == expected == viewer.drawn_summary()["drawn"]
    assert len(viewer.handle("/regions/centroids").batched_positions) == len(keep)
    assert viewer.handle("/regions/labels/MOp") is None and viewer.handle("/regions/labels/MOs") is not None
    total = len(viewer._meshes.faces)
    assert len(viewer._meshes.shown_faces(viewer.shown)) == total - _mesh_faces("MOp") - _mesh_faces("AUDp")
    # a ray from above MOp no longer picks MOp's mesh; a click on sphere instance k is the k-th shown region
    mop = scene.ccf_to_world(viewer.regions[["ap", "dv", "ml"]].to_numpy())[view.nodes.index("MOp")].astype(float)
    viewer._clicked(_click(mop + (0, 0, 10), (0.0, 0.0, -1.0)))
    assert viewer.selected is None or viewer.selected.node != "MOp"
    with pytest.raises(ConstraintError, match="'CP', 'MOpp' are not in the view 'NET-46'"):
        viewer.set_hidden({"MOpp", "CP"})
    viewer.set_hidden(())
    assert viewer.handle("/edges/all").points.shape[0] == _drawable(view.nodes)[1]


def test_hemisphere_toggle_on_both_hemispheres(viewer):
    import atlas

    graph = atlas.load_connectome("both").graph
    viewer.set_threshold(scene.DEFAULT_THRESHOLD)  # the module's viewer is shared
    view = views.build("both-hemispheres")  # the panel's source
    assert view.nodes == tuple(graph.nodes)
    src, dst, w = graph.edges()
    left = np.array([n.endswith("_L") for n in graph.nodes])
    drawn = (w >= scene.DEFAULT_THRESHOLD) & (src != dst)
    viewer.show(view)
    for side, keep in (("right", ~left), ("left", left), ("both", np.ones_like(left))):
        viewer.set_hidden((), hemisphere=side)
        expected = int((drawn & keep[src] & keep[dst]).sum())  # naive: edges with both ends on that side
        assert viewer.edges.n_segments == expected
        assert (expected > 0) == (side != "left")  # the injections were all in the right hemisphere
        assert len(viewer.handle("/regions/centroids").batched_positions) == int(keep.sum())
    with pytest.raises(UnknownNameError, match="hemisphere"):
        viewer.set_hidden((), hemisphere="middle")
    viewer.set_hidden((), hemisphere="both")


def test_region_tree_hides_a_region_and_a_division(viewer):
    viewer.set_threshold(scene.DEFAULT_THRESHOLD)  # the module's viewer is shared
    w = gui.build_gui(viewer, initial="connectome")
    tree = w["tree"]
    table = viewer.regions
    assert set(tree.groups) == {f"{d}" for d in table.division}
    assert sum(len(nodes) for _, _, nodes in tree.groups.values()) == 213
    tree.boxes["MOp"].value = False
    assert viewer.hidden == {"MOp"}
    _, every, thalamus = tree.groups["TH"]
    import atlas
    assert sorted(thalamus) == sorted(atlas.regions().query("division == 'TH'").acronym)
    every.value = False
    assert viewer.hidden == {"MOp", *thalamus} and all(not tree.boxes[n].value for n in thalamus)
    keep = [n for n in table.node if n not in viewer.hidden]
    assert viewer.edges.n_segments == _drawable(keep)[1]
    assert f"{_drawable(keep)[1]} drawn" in w["status"].content
    w["hemisphere"].value = "left"  # the shipped connectome is the right hemisphere only
    assert viewer.edges.n_segments == 0 and viewer.hemisphere == "left"
    viewer.set_hidden(())  # what the "Show every region" button does
    assert all(box.value for box in tree.boxes.values())  # the boxes follow the viewer
    w["hemisphere"].value = "both"


# -- a view as a link ------------------------------------------------------------------------------
def test_link_query_round_trip_and_bad_values():
    from atlas.viewer import share

    state = {"source": "community", "height": 0.65, "community": 3, "rank": 1, "seed": 2, "color_by": "division",
             "meshes": False, "centroids": True, "edges": True, "threshold": 0.0123, "hemisphere": "right",
             "selected": "MOp", "hidden": ["CP", "ACB"],
             "camera": {"position": (1.5, -2.0, 3.25), "look_at": (0.0, 0.0, 0.0), "up": (0.0, 0.0, 1.0),
                        "fov": 0.785398}}
    query = share.to_query(state)
    assert "initialCameraPosition=1.5%2C-2%2C3.25" in query  # viser's own parameter, read by its page
    assert "initialCameraFov=0.785398" in query
    assert share.from_query("?" + query) == state
    assert share.from_query("source=net46") == {"source": "net46"}  # a partial camera is no camera
    assert "camera" not in share.from_query("initialCameraPosition=1,2,3")
    with pytest.raises(ConstraintError, match="link parameter threshold must be a number, got 'lots'"):
        share.from_query("threshold=lots")
    with pytest.raises(ConstraintError, match="link parameter edges must be 1 or 0"):
        share.from_query("edges=maybe")
    with pytest.raises(ConstraintError, match="initialCameraUp must be three numbers"):
        share.from_query("initialCameraUp=0,1")
    with pytest.raises(ConstraintError, match="initialCameraFov must be a number, got 'nan'"):
        share.from_query("initialCameraFov=nan")


def test_a_link_restores_hidden_regions_and_hemisphere(viewer):
    from atlas.viewer import share

    w = gui.build_gui(viewer, initial="net46")
    w["color_by"].value = "division"
    w["threshold"].value = 0.2
    viewer.set_hidden({"AUDp"}, hemisphere="right")
    viewer.select("MOp")
    query = share.to_query(gui.view_state(viewer, w))
    w["source"].value, w["color_by"].value, w["threshold"].value = "NET-31", "role", 0.05
    viewer.set_hidden((), hemisphere="both")
    gui.restore_view(viewer, w, share.from_query(query))
    assert (viewer.view.name, viewer.color_by, viewer.threshold) == ("NET-46", "division", 0.2)
    assert viewer.hidden == {"AUDp"} and viewer.hemisphere == "right" and viewer.selected.node == "MOp"
    assert not w["tree"].boxes["AUDp"].value and w["hemisphere"].value == "right"
    with pytest.raises(UnknownNameError, match="colouring"):
        gui.restore_view(viewer, w, share.from_query("color_by=rainbow"))
    viewer.set_hidden((), hemisphere="both")



class _RecordedCamera:
    """A tab's camera that records what the server sets (nothing reported yet: no size)."""

    image_width = image_height = 0

    def __init__(self):
        object.__setattr__(self, "sets", [])

    def __setattr__(self, name, value):
        self.sets.append(name)
        object.__setattr__(self, name, value)


@pytest.mark.parametrize("source", ["net46", "given graph"])
def test_a_tab_opened_from_a_link_keeps_the_pages_camera_until_a_preset_is_chosen(source):
    # viser's page reads a link's camera from its URL; any pose the server sends as the tab connects
    # could land after it (CI saw the tab end at the preset), so none is sent
    viser_server = server.start_server(server.LOOPBACK, 0, quiet=True)
    try:
        cameras = {}
        for page_camera in (False, True):
            camera = cameras[page_camera] = _RecordedCamera()
            tab = SimpleNamespace(scene=viser_server.scene, flush=viser_server.flush, camera=camera)
            viewer = Viewer(viser_server, tab, page_camera=page_camera)
            view = views.preset("net46") if source == "net46" else views.positioned(
                topokit.from_numpy(np.array([[0, 1.0, 0], [0, 0, 2.0], [0.5, 0, 0]]), nodes=["AVA", "AVB", "PVC"]),
                {"AVA": (0, 0, 0), "AVB": (10, 0, 0), "PVC": (5, 5, 0)})  # placed by hand: a new frame
            viewer.show(view)
        assert "position" in cameras[False].sets  # framed on connection, as before
        assert cameras[True].sets == []
        viewer.set_camera("dorsal")  # a chosen preset moves it
        assert {"position", "look_at"} <= set(cameras[True].sets)
    finally:
        viser_server.stop()


# -- a graph placed by hand ------------------------------------------------------------------------
def test_view_graph_draws_nodes_and_directed_edges_without_meshes():
    import topokit

    rng = np.random.default_rng(3)
    matrix = rng.random((12, 12)) * (rng.random((12, 12)) < 0.3)
    nodes = [f"N{k}" for k in range(12)]
    positions = rng.normal(size=(12, 3)) * 50.0  # micrometres, say
    v = gui.view_graph(topokit.from_numpy(matrix, nodes=nodes, name="worm"), positions, port=0, quiet=True,
                       threshold=0.2)
    try:
        expected = int(((matrix >= 0.2) & ~np.eye(12, dtype=bool)).sum())  # the matrix, read directly
        assert v.view.name == "worm" and v.edges.n_segments == expected > 0
        assert v.handle("/regions/meshes") is None and not v.handle("/brain").visible
        assert len(v.handle("/regions/centroids").batched_positions) == 12
        assert v.handle("/regions/labels/N0") is not None  # few nodes: every one named
        # segments join the fitted positions of their endpoints (before the side offset)
        fitted = scene.fit_positions(positions)
        k = int(np.argmax(matrix * (matrix >= 0.2)))
        i, j = divmod(k, 12)
        row = np.flatnonzero((v.view.sources[v.edges.edge_index] == i) & (v.view.targets[v.edges.edge_index] == j))
        middle = v.edges.points[row[0]].mean(axis=0)
        assert np.linalg.norm(middle - (fitted[i] + fitted[j]) / 2) == pytest.approx(scene.EDGE_GAP, abs=1e-4)
        assert "strength (log scale" in gui.legend_html(v)
        with pytest.raises(ConstraintError, match="colour it by role"):
            v.set_color_by("allen")
        assert v.color_by == "role"  # the refused colouring left the viewer as it was
    finally:
        v.stop()
    with pytest.raises(InvalidGraphError, match=r"shape \(12, 3\)"):
        gui.view_graph(topokit.from_numpy(matrix, nodes=nodes), positions[:5], port=0, quiet=True)


# -- standalone HTML -------------------------------------------------------------------------------
def _embedded_messages(html: str) -> list[dict]:
    """The scene messages a viser standalone page carries (its base64 zstd msgpack recording)."""
    import base64

    import msgspec
    import zstandard

    raw = base64.b64decode(re.search(r'__VISER_EMBED_DATA__="([^"]+)"', html).group(1))
    inner = zstandard.ZstdDecompressor().decompress(raw[8:], max_output_size=int.from_bytes(raw[:8], "little"))
    length = int.from_bytes(inner[:8], "little")
    return [m for _, m in msgspec.msgpack.decode(inner[8:8 + length])["messages"]]


def test_topokit_view_html_is_a_standalone_scene(tmp_path, capsys):
    out = tmp_path / "net46.html"
    assert main(["view", "--preset", "net46", "--html", str(out), "--no-meshes"]) == 0
    assert "wrote" in capsys.readouterr().out
    html = out.read_text()
    assert html.startswith("<!doctype html>") and "127.0.0.1" not in html  # no server behind it
    assert not re.search(r'<script[^>]+src="http', html)  # the client is inline
    messages = _embedded_messages(html)
    labels = sorted(m["props"]["text"] for m in messages if m["type"] == "LabelMessage")
    assert labels == sorted(views.preset("net46").nodes)  # every region named
    kinds = {m["type"] for m in messages}
    assert {"LineSegmentsMessage", "BatchedMeshesMessage", "GlbMessage", "SetCameraPositionMessage"} <= kinds


def test_the_panels_html_export_keeps_the_focus_and_has_the_legend(viewer):
    gui.build_gui(viewer, initial="net46")
    viewer.select("MOp")
    html = gui.scene_html(viewer)
    legend = html[html.index('<div id="topokit-legend"'):]
    assert "out of MOp" in legend and "into MOp" in legend and f"Regions by {viewer.color_by}" in legend
    focus = [m for m in _embedded_messages(html) if m["type"] == "LineSegmentsMessage"
             and m["name"] == "/edges/selected"]
    assert len(focus) == 1  # MOp's out- and in-edges drawn on top, as in the tab
    viewer.select(None)


def test_html_export_leaves_hidden_regions_out():
    from atlas.viewer import export

    html = export.scene_html(views.preset("net46"), hidden={"MOp"}, hemisphere="right")
    labels = {m["props"]["text"] for m in _embedded_messages(html) if m["type"] == "LabelMessage"}
    assert labels == set(views.preset("net46").nodes) - {"MOp"}


def test_cli_refuses_screenshot_and_html_together(capsys):
    assert main(["view", "--screenshot", "x.png", "--html", "x.html"]) == 2
    assert "give --screenshot or --html, not both" in capsys.readouterr().err


def test_a_render_waits_for_its_own_tab_not_one_already_open():
    from atlas.viewer.screenshot import wait_for_client

    class Server:  # a person's tab (id 3) is open; the headless tab (id 7) connects on the third look
        looks = 0

        def get_clients(self):
            self.looks += 1
            return {3: "person"} if self.looks < 3 else {3: "person", 7: "headless"}

    assert wait_for_client(Server(), timeout=5, ignore={3}) == "headless"
    assert wait_for_client(Server(), timeout=5) == "person"
    with pytest.raises(ConstraintError, match="no browser connected"):
        wait_for_client(type("Empty", (), {"get_clients": lambda self: {}})(), timeout=0.2)


@pytest.mark.parametrize("name, canonical", [("NET-46", "net46"), ("net-31", "net31"), ("Net49", "net49"),
                                             ("NET-46-authors", "net46-authors"), ("NET-Rand", "netrand"),
                                             ("Both_Hemispheres", "both-hemispheres"), ("connectome", "connectome")])
def test_view_presets_are_accepted_as_the_docs_print_them(name, canonical):
    from brain_topokit.cli.main import build_parser

    assert build_parser(["view"]).parse_args(["view", "--preset", name]).preset == canonical


def test_an_unknown_view_preset_is_one_line_naming_the_choices(capsys):
    from brain_topokit.cli.main import main

    with pytest.raises(SystemExit) as info:
        main(["view", "--preset", "NET-99"])
    err = capsys.readouterr().err.strip().splitlines()
    assert info.value.code == 2 and len(err) == 1 and "invalid choice: 'NET-99'" in err[0] and "'net46'" in err[0]


def test_the_whole_connectome_opens_readable_and_the_community_view_on_a_readable_community():
    """At the paper's 0.05 the whole connectome draws 4,135 edges (a hairball) and community 1 at h=0.8
    holds 200 of 213 regions; the CLI opens them at the 500 strongest edges and on the largest
    community of at most 60 regions. NET-46 keeps the paper's threshold."""
    whole = views.connectome()
    loops = whole.sources != whole.targets
    t = scene.readable_threshold(whole.sources, whole.targets, whole.weights)
    assert int((whole.weights[loops] >= scene.DEFAULT_THRESHOLD).sum()) > 4000
    assert int((whole.weights[loops] >= t).sum()) == scene.READABLE_EDGES
    net46 = views.build("net46")
    assert scene.readable_threshold(net46.sources, net46.targets, net46.weights) == scene.DEFAULT_THRESHOLD
    k = views.readable_community(0.8)
    sizes = [len(m) for m in views.community_cut(0.8).node_sets]
    assert sizes[0] > 150 and sizes[k - 1] == max(s for s in sizes if s <= views.READABLE_REGIONS)
