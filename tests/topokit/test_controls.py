"""Control topologies for ablations (topokit.controls): what each keeps and what it destroys."""

from collections import Counter

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from topokit import InvalidGraphError, LayeredGraph, dense_like, shuffle_weights


def _random_layered(seed: int, n: int = 12, m: int = 40) -> LayeredGraph:
    rng = np.random.default_rng(seed)
    pairs = [(a, b) for a in range(n) for b in range(n) if a != b]
    chosen = rng.choice(len(pairs), size=m, replace=False)
    src, dst = np.array([pairs[k] for k in chosen]).T
    layers = ("input",) * 3 + ("hidden",) * (n - 5) + ("motor",) * 2
    return LayeredGraph(tuple(f"n{k}" for k in range(n)), layers, src, dst, rng.uniform(0.1, 5, m),
                        rng.choice([-1, 1], m), name="g")


@settings(max_examples=25, deadline=None)
@given(st.integers(0, 10_000), st.integers(0, 100))
def test_shuffle_weights_keeps_edges_and_signs_and_the_weight_multiset(graph_seed, seed):
    g = _random_layered(graph_seed)
    s = shuffle_weights(g, seed=seed)
    assert s.nodes == g.nodes and s.layers == g.layers
    np.testing.assert_array_equal(s.sources, g.sources)
    np.testing.assert_array_equal(s.targets, g.targets)
    np.testing.assert_array_equal(s.signs, g.signs)
    np.testing.assert_array_equal(np.sort(s.weights), np.sort(g.weights))


def test_shuffle_weights_moves_weights_and_is_seeded():
    g = _random_layered(0)
    a, b, c = shuffle_weights(g, seed=1), shuffle_weights(g, seed=1), shuffle_weights(g, seed=2)
    np.testing.assert_array_equal(a.weights, b.weights)
    assert not np.array_equal(a.weights, g.weights) and not np.array_equal(a.weights, c.weights)


@pytest.mark.parametrize("n_edges, expected_nodes", [(20, 5), (30, 6), (29, 6), (25, 5), (872, 30), (2070, 46)])
def test_dense_like_picks_the_complete_graph_closest_in_edges(n_edges, expected_nodes):
    n = 50
    rng = np.random.default_rng(n_edges)
    pairs = np.array([(a, b) for a in range(n) for b in range(n) if a != b])[rng.choice(n * (n - 1), n_edges, replace=False)]
    layers = ("input",) * 2 + ("hidden",) * (n - 3) + ("motor",)
    g = LayeredGraph(tuple(map(str, range(n))), layers, pairs[:, 0], pairs[:, 1], rng.uniform(1, 2, n_edges),
                     np.ones(n_edges))
    d = dense_like(g)
    assert d.n_nodes == expected_nodes  # hand-computed: n(n-1) = 20, 30, 30, 20 (|25-20| = |25-30|: smaller), 870, 2070
    assert d.n_edges == expected_nodes * (expected_nodes - 1)
    assert Counter(d.layers) == {"input": 2, "motor": 1, "hidden": expected_nodes - 3}
    adjacency = np.zeros((d.n_nodes, d.n_nodes), dtype=int)
    adjacency[d.sources, d.targets] += 1
    np.testing.assert_array_equal(adjacency, 1 - np.eye(d.n_nodes, dtype=int))  # every ordered pair once, no loops
    assert set(d.weights) <= set(g.weights)
    if d.n_edges <= g.n_edges:
        assert len(set(d.weights)) == d.n_edges  # drawn without replacement


def test_dense_like_net46_has_its_parameter_count_within_a_percent():
    from atlas.presets import net46
    from snn.policies import SNNPolicy

    g = net46()
    d = dense_like(g)
    p_ref, p_dense = SNNPolicy.from_graph(g, 17, 6).n_params, SNNPolicy.from_graph(d, 17, 6).n_params
    assert abs(p_dense - p_ref) / p_ref < 0.01
    assert abs((d.signs == 1).mean() - 0.7) < 0.01


@pytest.mark.parametrize("control", [shuffle_weights, dense_like])
def test_controls_refuse_what_is_not_a_layered_graph_with_edges(control):
    with pytest.raises(InvalidGraphError, match="LayeredGraph"):
        control(np.eye(3))
    empty = LayeredGraph(("a", "b"), ("input", "motor"), [], [], [], [])
    with pytest.raises(InvalidGraphError, match="no edges|has none"):
        control(empty)
