"""topokit.examples: each example graph is what its docstring says (checked on the dense matrix), a
fresh object per call, and exported from ``topokit`` under the same names."""

import inspect

import numpy as np

import topokit
import topokit.examples as examples


def _dense(g):
    return topokit.to_numpy(g)


def test_every_example_is_exported_lazily_and_documented():
    names = sorted(n for n, f in vars(examples).items()
                   if inspect.isfunction(f) and f.__module__ == "topokit.examples" and not n.startswith("_"))
    assert names == ["bowtie", "feed_forward_loop", "small_layered", "three_cycle", "tiny_layered", "two_triangles"]
    for name in names:
        assert getattr(topokit, name) is getattr(examples, name) and name in topokit.__all__
        assert "Examples\n" in getattr(examples, name).__doc__


def test_bowtie_and_two_triangles_by_hand():
    pairs = [(0, 1), (0, 2), (1, 2), (2, 3), (2, 4), (3, 4)]
    expected = np.zeros((5, 5))
    for i, j in pairs:
        expected[i, j] = expected[j, i] = 1
    b = examples.bowtie()
    assert not b.directed and b.nodes == tuple("abcde") and b.name == "bowtie"
    np.testing.assert_array_equal(_dense(b), expected)
    t = examples.two_triangles()
    assert t.directed and t.roles == ("sensory", "memory", "motor", "memory", "sensory")
    np.testing.assert_array_equal(_dense(t), np.triu(expected))  # every edge from the earlier to the later letter


def test_the_two_three_edge_triads():
    np.testing.assert_array_equal(_dense(examples.feed_forward_loop()), [[0, 1, 1], [0, 0, 1], [0, 0, 0]])
    np.testing.assert_array_equal(_dense(examples.three_cycle()), [[0, 1, 0], [0, 0, 1], [1, 0, 0]])
    assert topokit.motif_census(examples.feed_forward_loop())["030T"] == 1
    assert topokit.motif_census(examples.three_cycle())["030C"] == 1


def test_layered_examples():
    tiny = examples.tiny_layered()
    assert tiny.layers == ("input", "hidden", "motor") and sorted(tiny.edge_set()) == [("a", "b"), ("b", "c")]
    assert tiny.signs.tolist() == [1, -1]
    small = examples.small_layered()
    assert small.layers == ("input", "input", "hidden", "hidden", "motor")
    assert small.edge_set() == {("a", "c"), ("b", "d"), ("c", "d"), ("d", "c"), ("c", "e"), ("d", "e")}
    assert dict(zip(zip(small.sources.tolist(), small.targets.tolist()), small.signs.tolist())) == {
        (0, 2): 1, (1, 3): 1, (2, 3): -1, (3, 2): -1, (2, 4): 1, (3, 4): 1}


def test_each_call_builds_a_new_graph():
    assert examples.bowtie() is not examples.bowtie()
    assert examples.small_layered() is not examples.small_layered()
