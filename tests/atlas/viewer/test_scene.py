"""The viewer's geometry and views as plain arrays (no server, no browser).

Ground truth comes from outside the viewer: hand-computed cases, a naive loop over edges, and the
shipped files read directly (the connectome npz with numpy, the paper's region lists with csv).
"""

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from topokit.errors import ConstraintError, InvalidGraphError, UnknownNameError

from atlas import regions
from atlas.viewer import scene, views
from tests.support.data import bt_snn_rows


# -- coordinates ------------------------------------------------------------------------------------
def test_ccf_to_world_hand_cases():
    ap, dv, ml = scene.CENTER_UM
    np.testing.assert_allclose(scene.ccf_to_world([[ap, dv, ml]]), [[0, 0, 0]], atol=1e-6)
    np.testing.assert_allclose(scene.ccf_to_world([[ap - 1000, dv, ml]]), [[1, 0, 0]])  # anterior = +x
    np.testing.assert_allclose(scene.ccf_to_world([[ap, dv, ml + 1000]]), [[0, -1, 0]])  # right = -y
    np.testing.assert_allclose(scene.ccf_to_world([[ap, dv - 1000, ml]]), [[0, 0, 1]])  # dorsal = +z


def test_ccf_to_world_is_a_rotation_not_a_mirror():
    origin = scene.ccf_to_world([[0.0, 0.0, 0.0]])[0]
    basis = scene.ccf_to_world(np.eye(3) * 1000.0) - origin
    assert np.linalg.det(basis) == pytest.approx(1.0)
    np.testing.assert_allclose(basis @ basis.T, np.eye(3), atol=1e-6)


def test_right_hemisphere_centroids_land_on_the_right():
    table = regions()
    world = scene.ccf_to_world(table[["ap_um_right", "dv_um_right", "ml_um_right"]].to_numpy())
    assert (world[:, 1] < 0).all()


# -- colours ------------------------------------------------------------------------------------------
def test_hex_to_rgb_hand_cases():
    np.testing.assert_array_equal(scene.hex_to_rgb(["40A666", "#ffffff", "000000"]),
                                  [[64, 166, 102], [255, 255, 255], [0, 0, 0]])


def test_region_colors_by_role_division_and_allen():
    table = regions()
    by_role = scene.region_colors(table, "role")
    for role, rgb in zip(table.role, by_role):
        assert tuple(rgb) == scene.ROLE_COLORS[role]
    assert tuple(by_role[list(table.acronym).index("MOp")]) == (240, 190, 0)  # motor yellow, Fig. 3D-F
    by_division = scene.region_colors(table, "division")
    color_of = dict(zip(table.acronym, map(tuple, by_division)))
    # outside the isocortex one colour per division, the Allen division colour
    thalamus = table.division == "TH"
    assert {color_of[a] for a in table.acronym[thalamus]} == {tuple(scene.hex_to_rgb(["FF7080"])[0])}
    # inside it one colour per area, areas apart: MOp = MOs, SSp-bfd = SSs, MOp != SSp-bfd != VISp
    assert color_of["MOp"] == color_of["MOs"] and color_of["SSp-bfd"] == color_of["SSs"]
    assert len({color_of["MOp"], color_of["SSp-bfd"], color_of["VISp"], color_of["ACAd"]}) == 4
    iso = table.division == "Isocortex"
    assert len({color_of[a] for a in table.acronym[iso]}) == 17  # 17 areas share 17 Allen colours
    legend = dict(scene.region_legend(table[iso], "division"))
    assert legend["Isocortex SS"] == color_of["SSp-n"] and legend["Isocortex VIS"] == color_of["VISal"]
    cp = list(table.acronym).index("CP")
    assert tuple(scene.region_colors(table, "allen")[cp]) == (0x98, 0xD6, 0xF9)  # CP is 98D6F9 in the file
    with pytest.raises(UnknownNameError, match="role"):
        scene.region_colors(table, "rol")


def test_blend_ends_and_middle():
    np.testing.assert_array_equal(scene.blend((0, 100, 200), 0.0, (255, 255, 255)), [255, 255, 255])
    np.testing.assert_array_equal(scene.blend((0, 100, 200), 1.0, (255, 255, 255)), [0, 100, 200])
    np.testing.assert_array_equal(scene.blend((0, 100, 200), 0.5, (255, 255, 255)), [128, 178, 228])


# -- edges ------------------------------------------------------------------------------------------
def test_edge_geometry_hand_case():
    positions = np.array([[0, 0, 0], [1, 0, 0], [0, 1, 0]], dtype=np.float32)
    src, dst = [0, 1, 2, 2], [1, 2, 2, 0]
    w, signs = [1.0, 0.01, 5.0, 0.5], [1, 1, 1, -1]
    g = scene.edge_geometry(positions, src, dst, w, signs, threshold=0.05)
    assert g.edge_index.tolist() == [0, 3]  # 0.01 is under the threshold, 2 -> 2 is a self-loop
    # 0 -> 1 runs along +x; its right (seen from above, z up) is -y
    np.testing.assert_allclose(g.points[0], [[0, -scene.EDGE_GAP, 0], [1, -scene.EDGE_GAP, 0]], atol=1e-7)
    # 2 -> 0 runs along -y; its right is -x
    np.testing.assert_allclose(g.points[1], [[-scene.EDGE_GAP, 1, 0], [-scene.EDGE_GAP, 0, 0]], atol=1e-7)
    # the strongest drawable edge (1.0; the self-loop does not count) is drawn at full colour
    assert tuple(g.colors[0]) == scene.SIGN_COLORS[1]
    # 0.5 on the log scale from 0.05 to 1.0: opacity floor + (1 - floor) * log(10) / log(20)
    alpha = scene.FADE_FLOOR + (1 - scene.FADE_FLOOR) * np.log(10) / np.log(20)
    np.testing.assert_array_equal(g.colors[1], np.rint(255 + alpha * (np.array(scene.SIGN_COLORS[-1]) - 255)))
    assert g.segment_colors.shape == (2, 2, 3) and (g.segment_colors[:, 0] == g.segment_colors[:, 1]).all()


def test_unsigned_edges_take_the_strength_colour_map():
    positions = np.array([[0, 0, 0], [1, 0, 0], [0, 1, 0]], dtype=np.float32)
    g = scene.edge_geometry(positions, [0, 1, 2], [1, 2, 0], [0.05, 0.5, 5.0], None, threshold=0.05)
    np.testing.assert_array_equal(g.colors[0], scene.STRENGTH_MAP[0])  # weakest drawn: the map's start
    np.testing.assert_array_equal(g.colors[2], scene.STRENGTH_MAP[-1])  # strongest: its end
    np.testing.assert_array_equal(g.colors[1], scene.STRENGTH_MAP[2])  # half-way on the log scale
    teal_or_magenta = {scene.SIGN_COLORS[1], scene.SIGN_COLORS[-1]}
    assert not {tuple(c) for c in g.colors} & teal_or_magenta


def test_reciprocal_pair_lies_side_by_side():
    positions = np.array([[0, 0, 0], [3, 1, 2]], dtype=np.float32)
    g = scene.edge_geometry(positions, [0, 1], [1, 0], [1.0, 1.0], None, threshold=0.05)
    forward, backward = g.points[0], g.points[1][::-1]  # the reverse segment, turned around
    gap = np.linalg.norm(forward - backward, axis=1)
    np.testing.assert_allclose(gap, 2 * scene.EDGE_GAP, rtol=1e-5)
    # vertical segments are shifted too (about x), not left on top of each other
    up = scene.side_offset(np.array([[[0, 0, 0], [0, 0, 1]], [[0, 0, 1], [0, 0, 0]]], dtype=np.float32))
    assert np.linalg.norm(up[0, 0] - up[1, 1]) == pytest.approx(2 * scene.EDGE_GAP)


def test_arrowheads_point_along_their_edges():
    points = np.array([[[0, 0, 0], [2, 0, 0]], [[0, 0, 0], [0, 0, -1]], [[1, 1, 1], [1, 3, 1]]], dtype=np.float64)
    tips, wxyzs = scene.arrow_poses(points, back=0.25)
    np.testing.assert_allclose(tips, [[1.75, 0, 0], [0, 0, -0.75], [1, 2.75, 1]], atol=1e-6)
    for (w, x, y, z), seg in zip(wxyzs.astype(float), points):
        # rotate +z by the quaternion: the third column of its rotation matrix
        axis = np.array([2 * (x * z + w * y), 2 * (y * z - w * x), 1 - 2 * (x * x + y * y)])
        d = seg[1] - seg[0]
        np.testing.assert_allclose(axis, d / np.linalg.norm(d), atol=1e-6)


@settings(max_examples=60, deadline=None)
@given(st.lists(st.tuples(st.integers(0, 5), st.integers(0, 5), st.floats(1e-3, 20.0), st.sampled_from([-1, 1])),
                min_size=1, max_size=40),
       st.floats(0.0, 5.0), st.booleans())
def test_edge_geometry_draws_exactly_the_edges_at_or_above_threshold(edges, threshold, signed):
    positions = np.arange(18, dtype=np.float32).reshape(6, 3) ** 1.5
    src, dst, w, sg = (np.array(x) for x in zip(*edges))
    g = scene.edge_geometry(positions, src, dst, w, sg if signed else None, threshold)
    naive = [k for k, (s, t, wk, _) in enumerate(edges) if wk >= threshold and s != t]
    assert g.edge_index.tolist() == naive
    assert g.points.shape == (len(naive), 2, 3) and g.colors.shape == (len(naive), 3)
    for row, k in enumerate(naive):  # each segment within EDGE_GAP of its centroids
        np.testing.assert_allclose(np.linalg.norm(g.points[row] - positions[[src[k], dst[k]]], axis=1),
                                   scene.EDGE_GAP, rtol=1e-3)
    # stronger edges of one sign are never fainter (further from the background) than weaker ones
    for sign in (-1, 1):
        rows = [r for r, k in enumerate(naive) if sg[k] == sign or not signed]
        if len(rows) > 1:
            depth = (255 - g.colors[rows].astype(int)).sum(axis=1)
            order = np.argsort(w[g.edge_index[rows]], kind="stable")
            assert (np.diff(depth[order]) >= -1).all()


def test_edge_geometry_only_mask():
    positions = np.arange(9, dtype=np.float32).reshape(3, 3) ** 2
    g = scene.edge_geometry(positions, [0, 1, 2], [1, 2, 0], [1, 1, 1], [1, 1, 1], 0.05, only=[True, False, True])
    assert g.edge_index.tolist() == [0, 2]


def test_threshold_range():
    assert scene.threshold_range([0.0, 0.002, 3.0, 20.0]) == (0.002, 20.0)
    assert scene.threshold_range([]) == (1e-3, 1.0)


# -- picking, camera, search ----------------------------------------------------------------------
def test_pick_region_hand_cases():
    centers = np.array([[5.0, 0, 0], [10.0, 0, 0], [0, 5.0, 0]])
    assert scene.pick_region((0, 0, 0), (1, 0, 0), centers, 0.5) == 0  # first sphere along the ray
    assert scene.pick_region((20, 0, 0), (-1, 0, 0), centers, 0.5) == 1
    assert scene.pick_region((0, 0, 0), (0, 2, 0), centers, 0.5) == 2  # direction need not be unit
    assert scene.pick_region((0, 0, 0), (0, 0, 1), centers, 0.5) is None  # misses everything
    assert scene.pick_region((0, 0.6, 0), (1, 0, 0), centers, 0.5) is None  # passes just outside
    assert scene.pick_region((6, 0, 0), (1, 0, 0), centers[:1], 0.5) is None  # sphere behind the ray


def test_pick_triangle_hand_cases():
    tris = np.array([[[0, 0, 5], [1, 0, 5], [0, 1, 5]], [[0, 0, 2], [1, 0, 2], [0, 1, 2]]], dtype=np.float64)
    assert scene.pick_triangle((0.2, 0.2, 10), (0, 0, -1), tris) == 0  # the nearer one along the ray
    assert scene.pick_triangle((0.2, 0.2, 3), (0, 0, -1), tris) == 1  # the first is behind the origin
    assert scene.pick_triangle((0.8, 0.8, 10), (0, 0, -1), tris) is None  # outside both


@pytest.mark.parametrize("preset, axis, sign", [("dorsal", 2, 1), ("lateral", 1, -1), ("anterior", 0, 1)])
def test_camera_presets_look_from_the_named_side(preset, axis, sign):
    position, look_at, up = scene.camera_pose(preset)
    np.testing.assert_allclose(look_at, 0, atol=1e-9)
    assert sign * position[axis] == pytest.approx(np.linalg.norm(position))
    assert abs(np.dot(up, position)) < 1e-9  # up is perpendicular to the view direction


@pytest.mark.parametrize("preset", scene.CAMERA_PRESETS)
@pytest.mark.parametrize("panel", [0.0, 0.3])
def test_camera_presets_fit_the_brain_left_of_the_panel(preset, panel):
    vertices = scene.ccf_to_world(__import__("atlas").brain_outline().vertices).astype(float)
    aspect, fov = 1.6, np.deg2rad(45)
    position, look_at, up = scene.camera_pose(preset, vertices, fov=fov, aspect=aspect, panel=panel)
    forward = (look_at - position) / np.linalg.norm(look_at - position)
    right = np.cross(forward, up)
    rel = vertices - position
    depth = rel @ forward
    x = (rel @ right) / (depth * np.tan(fov / 2) * aspect)  # -1 .. 1 across the screen
    y = (rel @ up) / (depth * np.tan(fov / 2))
    assert (depth > 0).all() and np.abs(y).max() <= 1
    assert x.min() >= -1 and x.max() <= 1 - 2 * panel  # nothing under the panel
    assert max(np.abs(y).max(), (x.max() - x.min()) / (2 - 2 * panel)) > 0.75  # and not lost in the middle


def test_camera_unknown_preset():
    with pytest.raises(UnknownNameError, match="dorsal"):
        scene.camera_pose("dorsl")


def test_search_regions():
    table = regions()
    assert scene.search_regions("mop", table)[0] == "MOp"  # exact acronym first, any case
    found = scene.search_regions("thalamus", table, limit=50)
    assert found and all("thalamus" in n.lower() for n in table.set_index("acronym").loc[found, "name"])
    assert scene.search_regions("  ", table) == []
    assert scene.search_regions("zzzz", table) == []
    assert scene.search_regions("SSp", table)[0].startswith("SSp")


# -- views --------------------------------------------------------------------------------------------
def test_connectome_view_matches_the_shipped_matrix(oh2014_ipsi):
    w, acronyms = oh2014_ipsi
    v = views.connectome()
    assert v.nodes == tuple(acronyms) and v.n_nodes == 213
    off_diagonal = np.count_nonzero(w) - np.count_nonzero(np.diag(w))
    assert v.n_edges == off_diagonal == 16954 - 90
    np.testing.assert_allclose(v.weights, w[v.sources, v.targets])
    assert v.signs is None and v.signs_legend == ""  # the tracer data has no signs


def test_signed_views_say_where_their_signs_come_from():
    net46 = views.preset("net46")
    assert (net46.signs == 1).mean() == pytest.approx(0.7, abs=0.01)
    assert net46.signs_legend.startswith("signs: 70% excitatory, assigned at random") and "seed 0" in net46.signs_legend
    assert "authors' NET-46 file" in views.preset("net46-authors").signs_legend


def test_preset_views_match_the_paper_tables(oh2014_ipsi):
    w, acronyms = oh2014_ipsi
    for name, file in (("net31", "Circuit-31_regions.csv"), ("net46", "Circuit-46_regions.csv"),
                       ("net49", "Circuit-49_regions.csv")):
        listed = [r["acronym"] for r in bt_snn_rows(file)]
        v = views.preset(name)
        assert sorted(v.nodes) == sorted(listed)
        idx = [acronyms.index(a) for a in v.nodes]
        sub = w[np.ix_(idx, idx)]
        assert v.n_edges == np.count_nonzero(sub) - np.count_nonzero(np.diag(sub))


def test_authors_net46_view_has_their_edges_and_signs():
    rows = bt_snn_rows("Halfcheetah_46_edges.csv")
    v = views.preset("net46-authors")
    assert v.n_edges == len(rows) == 720
    ours = {(v.nodes[s], v.nodes[t]): int(g) for s, t, g in zip(v.sources, v.targets, v.signs)}
    theirs = {(r["src_region"], r["dst_region"]): 1 if r["type"] == "ex" else -1 for r in rows}
    assert ours == theirs
    # colour by layer as Figure 3D-F: the two motor-layer regions are yellow
    assert sum(r == "motor" for r in v.roles) == 2


def test_view_strengths_against_a_dense_matrix():
    v = views.preset("net46")
    dense = np.zeros((v.n_nodes, v.n_nodes))
    dense[v.sources, v.targets] = v.weights
    s_in, s_out = v.strengths()
    np.testing.assert_allclose(s_in, dense.sum(axis=0))
    np.testing.assert_allclose(s_out, dense.sum(axis=1))


def test_net_rand_view_keeps_nodes_and_edge_count():
    a, b = views.net_rand(0), views.net_rand(1)
    net46 = views.preset("net46")
    assert a.nodes == net46.nodes and a.n_edges == net46.n_edges
    assert set(zip(a.sources, a.targets)) != set(zip(b.sources, b.targets))


def test_placement_left_suffix_and_unknown_names():
    table = views.placement(["MOp", "MOp_L"])
    assert table.hemisphere.tolist() == ["right", "left"]
    assert table.ml[0] > 5700 > table.ml[1]
    with pytest.raises(InvalidGraphError) as err:
        views.placement(["MOp", "neuron1", "MOpp", "VISP_L", "ACAd_L"])
    message = str(err.value)
    assert message.startswith("3 nodes are not an Allen region acronym: 'neuron1', 'MOpp' (did you mean 'MOp'")
    assert "'VISP_L' (did you mean 'VISp'" in message and "ACAd" not in message and "X_L" in message
    assert "\n" not in message and "acronyms)s" not in message


def test_file_view(tmp_path):
    path = tmp_path / "mini.csv"
    path.write_text("source,target,weight\nMOp,SSp-bfd,0.5\nSSp-bfd,MOp,0.2\nMOp,MOp,1.0\n")
    v = views.build("file", path=path)
    assert v.nodes == ("MOp", "SSp-bfd") and v.n_edges == 2  # the self-loop is not drawn
    bad = tmp_path / "bad.csv"
    bad.write_text("source,target,weight\nneuron1,neuron2,0.5\n")
    with pytest.raises(InvalidGraphError, match="centroid"):
        views.build("file", path=bad)
    assert views.build("file", path=path).signs is None


def test_unknown_source_and_bad_height():
    with pytest.raises(UnknownNameError, match="net46"):
        views.build("net64")
    for height in (1.5, -0.1, float("nan")):
        with pytest.raises(ConstraintError, match="cut height must be a number >= 0 and <= 1"):
            views.build("net46", height=height)


def test_srgb_to_linear_hand_values():
    # IEC 61966-2-1: 0 and 255 are fixed; 128/255 = 0.502 -> ((0.502 + 0.055) / 1.055) ** 2.4 = 0.2159
    np.testing.assert_array_equal(scene.srgb_to_linear([0, 255, 128, 10]), [0, 255, 55, 1])


# -- hiding regions and graphs placed by hand --------------------------------------------------------
def test_shown_regions_hand_cases():
    nodes, sides = ["MOp", "MOp_L", "CP", "AVA"], ["right", "left", "right", ""]
    assert scene.shown_regions(nodes, sides).tolist() == [True, True, True, True]
    assert scene.shown_regions(nodes, sides, {"CP"}, "right").tolist() == [True, False, False, True]
    assert scene.shown_regions(nodes, sides, (), "left").tolist() == [False, True, False, True]
    with pytest.raises(UnknownNameError, match="'lft'; did you mean 'left'"):
        scene.shown_regions(nodes, sides, (), "lft")


@settings(max_examples=40, deadline=None)
@given(st.lists(st.tuples(*[st.floats(-1e4, 1e4, allow_nan=False)] * 3), min_size=2, max_size=30, unique=True))
def test_fit_positions_is_a_centred_similarity_into_the_brain_box(points):
    p = np.asarray(points)
    fitted = scene.fit_positions(p).astype(float)
    extent = p.max(axis=0) - p.min(axis=0)
    if extent.max() < 1e-3:
        return
    # one scale factor: every distance is multiplied by the same number
    d_in = np.linalg.norm(p[:, None] - p[None], axis=-1)
    d_out = np.linalg.norm(fitted[:, None] - fitted[None], axis=-1)
    far = d_in > 1e-3 * d_in.max()
    ratio = d_out[far] / d_in[far]
    np.testing.assert_allclose(ratio, ratio[0], rtol=1e-3)
    # centred, inside the box, touching it on at least one axis
    box = np.asarray(scene.BRAIN_BOX_MM)
    np.testing.assert_allclose((fitted.max(axis=0) + fitted.min(axis=0)) / 2, 0, atol=1e-3 * box.max())
    span = fitted.max(axis=0) - fitted.min(axis=0)
    assert (span <= box * (1 + 1e-4)).all() and np.isclose(span / box, 1, rtol=1e-3).any()


def _worm():
    import topokit
    matrix = np.array([[0, 1.0, 0, 0.2], [0, 0, 2.0, 0], [0.5, 0, 0, 0], [0, 0, 0.01, 0]])
    return topokit.from_numpy(matrix, nodes=["AVA", "AVB", "PVC", "DVA"], name="worm")


def test_positioned_view_from_an_array_or_a_mapping():
    g = _worm()
    xyz = np.array([[0, 0, 0], [10, 0, 0], [5, 5, 0], [5, 0, 8.0]])
    by_array = views.positioned(g, xyz)
    by_name = views.positioned(g, {n: tuple(p) for n, p in zip(reversed(g.nodes), xyz[::-1])})
    np.testing.assert_array_equal(by_array.positions, by_name.positions)
    np.testing.assert_allclose(by_array.positions, scene.fit_positions(xyz))
    assert not by_array.allen and by_array.name == "worm" and by_array.signs is None
    table, world = views.layout(by_array)
    assert list(table.node) == list(g.nodes) and set(table.hemisphere) == {""} and set(table.role) == {"other"}
    np.testing.assert_array_equal(world, by_array.positions)
    # its edges: the matrix's non-zero cells, drawn from source to target
    geom = scene.edge_geometry(world, by_array.sources, by_array.targets, by_array.weights, threshold=0.05)
    drawn = {(g.nodes[by_array.sources[k]], g.nodes[by_array.targets[k]]) for k in geom.edge_index}
    assert drawn == {("AVA", "AVB"), ("AVA", "DVA"), ("AVB", "PVC"), ("PVC", "AVA")}  # DVA -> PVC is 0.01


def test_positioned_view_bad_positions_are_named():
    g = _worm()
    with pytest.raises(InvalidGraphError, match=r"positions has no entry for 2 nodes: 'PVC', 'DVA'"):
        views.positioned(g, {"AVA": (0, 0, 0), "AVB": (1, 0, 0)})
    with pytest.raises(InvalidGraphError, match=r"shape \(4, 3\), one \(x, y, z\) row per node of the graph, got \(4, 2\)"):
        views.positioned(g, np.zeros((4, 2)))
    with pytest.raises(InvalidGraphError, match="positions must be finite; rows 2 are not"):
        views.positioned(g, [[0, 0, 0], [1, 0, 0], [np.nan, 0, 0], [0, 1, 0]])
    with pytest.raises(InvalidGraphError, match="positions must be numbers"):
        views.positioned(g, [["a", 0, 0]] * 4)
    with pytest.raises(ConstraintError, match="topokit.Graph or LayeredGraph, got list"):
        views.positioned([[0, 1], [1, 0]], np.zeros((2, 3)))
