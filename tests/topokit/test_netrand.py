"""NET-Rand: same layers and edge count, 70/30 signs, seeded; the degree-preserving variant keeps degrees."""

import warnings

import numpy as np
import pytest
from hypothesis import example, given, settings
from hypothesis import strategies as st

from topokit import LayeredGraph
from topokit.errors import ConstraintError, InvalidGraphError, UnknownNameError
from topokit.netrand import net_rand


@st.composite
def graphs(draw):
    n = draw(st.integers(3, 12))
    cells = [(i, j) for i in range(n) for j in range(n) if i != j]
    chosen = draw(st.lists(st.sampled_from(cells), unique=True, min_size=1, max_size=len(cells)))
    layers = tuple(draw(st.sampled_from(["input", "hidden", "motor"])) for _ in range(n))
    w = draw(st.lists(st.floats(0.01, 10), min_size=len(chosen), max_size=len(chosen)))
    return LayeredGraph(tuple(f"n{i}" for i in range(n)), layers, [c[0] for c in chosen], [c[1] for c in chosen],
                        w, [1] * len(chosen))


def refusal_odds(lg, model) -> float:
    """How likely a correct degree chain is to refuse ``lg``: it gives up after 10 proposals per edge with none
    accepted (topokit.nulls), so with p the share of its proposals (ordered pairs of distinct edges) that a
    switch accepts (four distinct end nodes, both switched edges absent), (1 - p) ** (10 m); 0 for G(n, m)."""
    edges, m = lg.edge_set(), lg.n_edges
    if model == "erdos_renyi":
        return 0.0
    if m < 2:
        return 1.0
    valid = sum(1 for (a, b) in edges for (c, d) in edges
                if len({a, b, c, d}) == 4 and (a, d) not in edges and (c, b) not in edges)
    return (1 - valid / (m * (m - 1))) ** (10 * m)


#: a near-rigid graph (4 of 240 degree proposals switch): seed 1's chain gives up, as 7% of them do
NEAR_RIGID = LayeredGraph(tuple(f"n{i}" for i in range(5)), ("input",) * 5,
                          [0, 0, 0, 0, 1, 1, 1, 1, 2, 2, 2, 3, 3, 3, 3, 4], [1, 2, 3, 4, 0, 2, 3, 4, 1, 3, 4, 0, 1, 2, 4, 0],
                          [1.0] * 16, [1] * 16)


@settings(max_examples=60, deadline=None)
@given(graphs(), st.integers(0, 2**32 - 1), st.sampled_from(["erdos_renyi", "degree", "degree_reciprocal"]))
@example(NEAR_RIGID, 1, "degree")
def test_invariants(lg, seed, model):
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")  # few accepted switches on tiny graphs
        try:
            r = net_rand(lg, null_model=model, seed=seed)
        except ConstraintError:  # the chain switched nothing: the degree sequence admits (almost) only the graph
            assert model == "degree_reciprocal" or refusal_odds(lg, model) > 1e-9
            return
    assert r.nodes == lg.nodes and r.layers == lg.layers and r.n_edges == lg.n_edges
    assert not np.any(r.sources == r.targets)
    assert len(r.edge_set()) == r.n_edges  # no repeated edge
    assert sorted(r.weights.tolist()) == sorted(lg.weights.tolist())  # weights reused, never invented
    assert r.n_excitatory == round(0.7 * r.n_edges)
    if model != "erdos_renyi":
        n = lg.n_nodes
        np.testing.assert_array_equal(np.bincount(r.sources, minlength=n), np.bincount(lg.sources, minlength=n))
        np.testing.assert_array_equal(np.bincount(r.targets, minlength=n), np.bincount(lg.targets, minlength=n))
        for node in range(n):  # every node keeps its own out-weights
            assert sorted(r.weights[r.sources == node]) == sorted(lg.weights[lg.sources == node])
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        again = net_rand(lg, null_model=model, seed=seed)
    assert again.edge_set() == r.edge_set() and np.array_equal(again.signs, r.signs)


def test_uniform_covers_every_off_diagonal_pair_evenly():
    # 4 nodes, 3 edges: over many seeds each of the 12 off-diagonal cells is hit ~ 3/12 of the time
    lg = LayeredGraph(tuple("abcd"), ("input", "hidden", "hidden", "motor"), [0, 1, 2], [1, 2, 3], [1.0, 2.0, 3.0], [1, 1, 1])
    hits = np.zeros((4, 4))
    for seed in range(2000):
        r = net_rand(lg, seed=seed)
        hits[r.sources, r.targets] += 1
    assert hits.diagonal().sum() == 0
    off = hits[~np.eye(4, dtype=bool)] / 2000
    assert np.all(np.abs(off - 0.25) < 0.04)


def test_degree_variant_actually_rewires():
    rng = np.random.default_rng(0)
    cells = [(i, j) for i in range(30) for j in range(30) if i != j]
    pick = rng.choice(len(cells), 150, replace=False)
    src, dst = zip(*[cells[k] for k in pick])
    lg = LayeredGraph(tuple(map(str, range(30))), ("hidden",) * 30, src, dst, np.ones(150), np.ones(150))
    r = net_rand(lg, null_model="degree", seed=1)
    assert len(r.edge_set() & lg.edge_set()) < 0.5 * 150


def test_self_loops_stay_in_place():
    lg = LayeredGraph(tuple("abcde"), ("input", "hidden", "hidden", "hidden", "motor"), [0, 1, 2, 3, 1, 2],
                      [1, 2, 3, 4, 1, 2], [1.0, 2.0, 3.0, 4.0, 5.0, 6.0], [1] * 6)
    for model in ("erdos_renyi", "degree"):
        r = net_rand(lg, null_model=model, seed=0)
        loops = {(s, t, w) for s, t, w in zip(r.sources, r.targets, r.weights) if s == t}
        assert loops == {(1, 1, 5.0), (2, 2, 6.0)} and r.n_edges == 6


def test_bad_input():
    lg = LayeredGraph(("a", "b", "c"), ("input", "hidden", "motor"), [0, 1], [1, 2], [1.0, 1.0], [1, 1])
    with pytest.raises(UnknownNameError, match="null model"):
        net_rand(lg, null_model="erdos")
    with pytest.raises(ConstraintError, match="swaps_per_edge must be a number > 0 and <= 1000, got -1"):
        net_rand(lg, null_model="degree", swaps_per_edge=-1)
    with pytest.raises(InvalidGraphError, match="LayeredGraph.from_graph"):
        net_rand(lg.to_graph())
