"""LayeredGraph: construction rules, serialisation round trips, adapters and the Figure 3 drawing."""

import matplotlib

matplotlib.use("Agg")

import networkx as nx
import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from topokit import Graph, LayeredGraph
from topokit.errors import ConstraintError, GraphFormatError, InvalidGraphError, UnknownNameError


@st.composite
def layered_graphs(draw):
    n = draw(st.integers(2, 9))
    layers = draw(st.lists(st.sampled_from(["input", "hidden", "motor"]), min_size=n, max_size=n))
    pairs = draw(st.lists(st.tuples(st.integers(0, n - 1), st.integers(0, n - 1)), unique=True, max_size=30))
    weights = draw(st.lists(st.floats(1e-12, 1e6, allow_nan=False), min_size=len(pairs), max_size=len(pairs)))
    signs = draw(st.lists(st.sampled_from([1, -1]), min_size=len(pairs), max_size=len(pairs)))
    names = tuple(draw(st.lists(st.text("abcXYZ-_1", min_size=1, max_size=6), min_size=n, max_size=n, unique=True)))
    src = [p[0] for p in pairs]
    dst = [p[1] for p in pairs]
    return LayeredGraph(names, tuple(layers), src, dst, weights, signs, name=draw(st.text("abc ", max_size=5)))


def assert_same(a: LayeredGraph, b: LayeredGraph):
    assert a.nodes == b.nodes and a.layers == b.layers and a.name == b.name
    for field in ("sources", "targets", "weights", "signs"):
        np.testing.assert_array_equal(getattr(a, field), getattr(b, field))


@settings(max_examples=40, deadline=None)
@given(layered_graphs())
def test_json_round_trip_is_exact(lg):
    assert_same(LayeredGraph.from_json(lg.to_json()), lg)


@settings(max_examples=25, deadline=None)
@given(layered_graphs())
def test_graphml_round_trip_is_exact(tmp_path_factory, lg):
    path = tmp_path_factory.mktemp("g") / "x.graphml"
    assert_same(LayeredGraph.load(lg.save(path)), lg)


def test_save_is_atomic_and_by_suffix(tmp_path):
    lg = LayeredGraph(("a", "b"), ("input", "motor"), [0], [1], [0.5], [1])
    lg.save(tmp_path / "g.json")
    assert [p.name for p in tmp_path.iterdir()] == ["g.json"]
    with pytest.raises(GraphFormatError, match="suffix"):
        lg.save(tmp_path / "g.txt")
    (tmp_path / "bad.json").write_text('{"format": "other"}')
    with pytest.raises(GraphFormatError, match="not a LayeredGraph"):
        LayeredGraph.load(tmp_path / "bad.json")


@pytest.mark.parametrize("text, message", [
    ("[1, 2]", "not a LayeredGraph"),
    ('{"format": "topokit.LayeredGraph", "nodes": ["a"]}', "lacks the field 'layers'"),
    ('{"format": "topokit.LayeredGraph", "nodes": ["a", "b"], "layers": ["input", "motor"], "sources": ["x"], '
     '"targets": [1], "weights": [1.0], "signs": [1]}', "malformed field"),
])
def test_malformed_layered_json_raises_format_errors(text, message):
    with pytest.raises(GraphFormatError, match=message):
        LayeredGraph.from_json(text)


def test_malformed_layered_graphml_raises_format_error(tmp_path):
    import networkx as nx

    g = nx.DiGraph()
    g.add_node("a", layer="input")
    g.add_node("b", layer="motor")
    g.add_edge("a", "b", weight="heavy", sign=1)
    with pytest.raises(GraphFormatError, match="malformed field"):
        LayeredGraph.from_networkx(g)


def small():
    # hand-made: a(input) -> c(hidden) +, b(input) -> c -, c -> d(motor) +, d -> a -
    return LayeredGraph(("a", "b", "c", "d"), ("input", "input", "hidden", "motor"),
                        [0, 1, 2, 3], [2, 2, 3, 0], [1.0, 2.0, 3.0, 4.0], [1, -1, 1, -1], name="toy")


def test_figures_by_hand():
    s = small().summary()
    assert (s["n_input"], s["n_hidden"], s["n_motor"]) == (2, 1, 1)
    assert (s["n_edges"], s["n_excitatory"], s["n_inhibitory"]) == (4, 2, 2)
    assert s["sparsity"] == pytest.approx(1 - 4 / 12)
    frame = small().to_frame()
    assert list(frame.source) == ["a", "b", "c", "d"] and list(frame.target_layer) == ["hidden", "hidden", "motor", "input"]


def test_networkx_and_igraph_carry_every_attribute():
    lg = small()
    g = lg.to_networkx()
    assert isinstance(g, nx.DiGraph) and g.nodes["b"]["layer"] == "input"
    assert g.edges["b", "c"] == {"weight": 2.0, "sign": -1, "order": 1}
    ig = lg.to_igraph()
    assert ig.is_directed() and ig.vs["layer"] == list(lg.layers)
    assert [(ig.vs[e.source]["name"], ig.vs[e.target]["name"], e["weight"], e["sign"]) for e in ig.es] == [
        ("a", "c", 1.0, 1), ("b", "c", 2.0, -1), ("c", "d", 3.0, 1), ("d", "a", 4.0, -1)]
    assert lg.edge_set() == {("a", "c"), ("b", "c"), ("c", "d"), ("d", "a")}
    assert lg.to_graph().weight("d", "a") == 4.0


def test_from_graph_uses_source_weights_and_drops_loops_unless_asked():
    w = np.array([[5.0, 1.0, 0.0], [0.0, 0.0, 2.0], [3.0, 0.0, 0.0]])
    g = Graph(w, nodes=("s", "h", "m"), roles=("sensory", "memory", "motor"))
    lg = LayeredGraph.from_graph(g, seed=0)
    assert lg.layers == ("input", "hidden", "motor")
    assert sorted(zip(lg.sources.tolist(), lg.targets.tolist(), lg.weights.tolist())) == [(0, 1, 1.0), (1, 2, 2.0), (2, 0, 3.0)]
    assert LayeredGraph.from_graph(g, self_loops=True, seed=0).n_edges == 4
    lg2 = LayeredGraph.from_graph(g, role_to_layer={"memory": "input"}, seed=0)
    assert lg2.layers == ("input", "input", "motor")


def test_bad_input_is_named():
    g = Graph(np.ones((2, 2)), nodes=("x", "y"), roles=("sensory", "motor"))
    with pytest.raises(UnknownNameError, match="layer 'hiden'.*'hidden'"):
        LayeredGraph(("a",), ("hiden",), [], [], [], [])
    with pytest.raises(UnknownNameError, match="layer 'output'"):
        LayeredGraph.from_graph(g, role_to_layer={"motor": "output"})
    with pytest.raises(ConstraintError, match="no roles"):
        LayeredGraph.from_graph(Graph(np.ones((2, 2))))
    with pytest.raises(InvalidGraphError, match="directed"):
        LayeredGraph.from_graph(g.to_undirected())
    with pytest.raises(InvalidGraphError, match="twice"):
        LayeredGraph(("a", "b"), ("input", "motor"), [0, 0], [1, 1], [1.0, 1.0], [1, 1])


def test_drawing_follows_figure_3_conventions():
    lg = small()
    ax = lg.plot()
    scatters = {c.get_label().split()[0]: c for c in ax.collections if c.get_label().split()[0] in ("input", "hidden", "motor")}
    lines = {c.get_label().split()[0]: c for c in ax.collections if c.get_label().split()[0] in ("excitatory", "inhibitory")}
    # inputs on top, motor at the bottom, hidden between
    y = {k: c.get_offsets()[:, 1] for k, c in scatters.items()}
    assert y["input"].min() > y["hidden"].max() and y["hidden"].min() > y["motor"].max()
    colours = {k: matplotlib.colors.to_hex(c.get_facecolor()[0]) for k, c in scatters.items()}
    assert colours == {"input": matplotlib.colors.to_hex("tab:red"), "hidden": matplotlib.colors.to_hex("tab:blue"),
                       "motor": matplotlib.colors.to_hex("gold")}
    assert len(lines["excitatory"].get_segments()) == 2 and len(lines["inhibitory"].get_segments()) == 2
    assert matplotlib.colors.to_hex(lines["excitatory"].get_colors()[0]) == matplotlib.colors.to_hex("tab:blue")
    assert matplotlib.colors.to_hex(lines["inhibitory"].get_colors()[0]) == matplotlib.colors.to_hex("tab:red")
    # the inhibitory b -> c segment starts at b's marker and ends at c's
    pos = {n: p for k, c in scatters.items() for n, p in zip([x for x, layer in zip(lg.nodes, lg.layers) if layer == k], c.get_offsets())}
    seg = lines["inhibitory"].get_segments()[0]
    np.testing.assert_allclose(seg, [pos["b"], pos["c"]])
    # marker shapes: inverted triangle, circle, triangle
    from matplotlib.markers import MarkerStyle

    for layer, marker in (("input", "v"), ("hidden", "o"), ("motor", "^")):
        expected = MarkerStyle(marker).get_path().transformed(MarkerStyle(marker).get_transform()).vertices
        got = scatters[layer].get_paths()[0].vertices
        np.testing.assert_allclose(got, expected)


def test_failed_save_leaves_the_old_file_and_no_temporary(tmp_path, monkeypatch):
    lg = LayeredGraph(("a", "b"), ("input", "motor"), [0], [1], [0.5], [1])
    path = lg.save(tmp_path / "g.graphml")
    before = path.read_bytes()

    def broken(graph, where):
        where.write_text("<partial")
        raise OSError("disk full")

    monkeypatch.setattr(nx, "write_graphml", broken)
    with pytest.raises(OSError, match="disk full"):
        lg.save(path)
    assert path.read_bytes() == before and [p.name for p in tmp_path.iterdir()] == ["g.graphml"]
