"""Null graphs preserve what they claim, sample uniformly what they can reach, and refuse the impossible."""

from __future__ import annotations

from collections import Counter

import numpy as np
import pytest
from scipy import stats

import topokit
from topokit.errors import ConstraintError, InvalidGraphError, UnknownNameError
from topokit.nulls import null_batches


def random_adjacency(n, p, seed, mutual=0.0):
    rng = np.random.default_rng(seed)
    a = rng.random((n, n)) < p
    a |= (rng.random((n, n)) < mutual) & a.T  # add some reciprocal pairs
    np.fill_diagonal(a, False)
    return a


def nulls_of(a, count, model, seed=0, swaps=10):
    return np.concatenate([b.adjacency for b in null_batches(a, count, model, swaps, np.random.default_rng(seed))])


def reachable(a, reciprocal: bool) -> set[frozenset]:
    """Every graph the sequential switch chain reaches from ``a`` (naive breadth-first search)."""

    def moves(edges):
        edges = set(edges)
        pair_empty = (lambda x, y: (x, y) not in edges and (y, x) not in edges) if reciprocal else \
            (lambda x, y: (x, y) not in edges)
        singles = [e for e in edges if not reciprocal or (e[1], e[0]) not in edges]
        for (a_, b_), (c, d) in ((e, f) for e in singles for f in singles if e < f):
            if len({a_, b_, c, d}) == 4 and pair_empty(a_, d) and pair_empty(c, b_):
                yield frozenset(edges - {(a_, b_), (c, d)} | {(a_, d), (c, b_)})
        if reciprocal:
            pairs = sorted({tuple(sorted(e)) for e in edges if (e[1], e[0]) in edges})
            for (a_, b_), (c, d) in ((e, f) for e in pairs for f in pairs if e < f):
                if len({a_, b_, c, d}) < 4:
                    continue
                for (w, x), (y, z) in (((a_, d), (c, b_)), ((a_, c), (b_, d))):
                    if pair_empty(w, x) and pair_empty(y, z):
                        old = {(a_, b_), (b_, a_), (c, d), (d, c)}
                        yield frozenset(edges - old | {(w, x), (x, w), (y, z), (z, y)})

    start = frozenset(zip(*map(tuple, np.nonzero(a))))
    seen, todo = {start}, [start]
    while todo:
        for nxt in moves(todo.pop()):
            if nxt not in seen:
                seen.add(nxt)
                todo.append(nxt)
    return seen


def as_state(x) -> frozenset:
    return frozenset(zip(*map(tuple, np.nonzero(x))))


# -- invariants -----------------------------------------------------------------------------------
def test_erdos_renyi_keeps_node_and_edge_counts_and_spreads_edges_evenly():
    a = random_adjacency(6, 0.3, 1)
    m, cells = int(a.sum()), 30
    nulls = nulls_of(a, 3000, "erdos_renyi")
    assert nulls.shape == (3000, 6, 6)
    assert (nulls.sum(axis=(1, 2)) == m).all()
    assert not nulls[:, np.arange(6), np.arange(6)].any()
    occupancy = nulls.sum(axis=0)[~np.eye(6, dtype=bool)]  # each cell ~ Binomial(3000, m / 30)
    expected, sd = 3000 * m / cells, np.sqrt(3000 * m / cells * (1 - m / cells))
    assert np.abs(occupancy - expected).max() < 5 * sd


@pytest.mark.parametrize("seed", [0, 1, 2])
def test_degree_nulls_keep_every_in_and_out_degree(seed):
    a = random_adjacency(25, 0.25, seed, mutual=0.5)
    nulls = nulls_of(a, 60, "degree", seed)
    assert (nulls.sum(axis=2) == a.sum(axis=1)).all() and (nulls.sum(axis=1) == a.sum(axis=0)).all()
    assert not nulls[:, np.arange(25), np.arange(25)].any()
    assert sum(not np.array_equal(x, a) for x in nulls) == 60  # and they are rewired


@pytest.mark.parametrize("seed", [0, 1, 2])
def test_reciprocal_nulls_keep_degrees_and_reciprocal_pairs(seed):
    a = random_adjacency(25, 0.25, seed, mutual=0.5)
    mutual = a & a.T
    nulls = nulls_of(a, 60, "degree_reciprocal", seed)
    assert (nulls.sum(axis=2) == a.sum(axis=1)).all() and (nulls.sum(axis=1) == a.sum(axis=0)).all()
    null_mutual = nulls & nulls.transpose(0, 2, 1)
    assert (null_mutual.sum(axis=2) == mutual.sum(axis=1)).all()  # each node's reciprocal pairs
    assert (null_mutual.sum(axis=(1, 2)) == mutual.sum()).all()
    assert not nulls[:, np.arange(25), np.arange(25)].any()
    assert sum(not np.array_equal(x, a) for x in nulls) == 60
    assert sum(not np.array_equal(x & x.T, mutual) for x in nulls) > 50  # mutual pairs move too


# -- uniform over what the chain can reach ---------------------------------------------------------
@pytest.mark.parametrize("model, n, edges, n_states, swaps", [
    ("degree", 5, [(0, 1), (1, 2), (2, 3), (3, 4), (4, 0), (0, 2), (1, 3)], 64, 10),
    # few switches are accepted here (10 per edge leave it visibly unmixed), so more are proposed
    ("degree_reciprocal", 6, [(0, 1), (1, 0), (2, 3), (3, 2), (0, 2), (1, 3), (4, 0), (2, 5), (5, 4), (3, 4)], 114, 50),
])
def test_switch_nulls_are_uniform_over_the_reachable_graphs(model, n, edges, n_states, swaps):
    a = np.zeros((n, n), dtype=bool)
    for s, t in edges:
        a[s, t] = True
    states = reachable(a, reciprocal=model == "degree_reciprocal")
    assert len(states) == n_states
    draws = 40 * len(states)
    seen = Counter(as_state(x) for x in nulls_of(a, draws, model, seed=7, swaps=swaps))
    assert set(seen) <= states
    counts = np.array([seen.get(s, 0) for s in states])
    assert stats.chisquare(counts).pvalue > 1e-4, (len(states), counts.min(), counts.max())


# -- determinism ------------------------------------------------------------------------------------
@pytest.mark.parametrize("model", topokit.NULL_MODELS)
def test_same_seed_same_nulls(model):
    g = topokit.Graph(random_adjacency(12, 0.3, 5, mutual=0.5).astype(float))
    one, two = topokit.null_graphs(g, 5, model, seed=11), topokit.null_graphs(g, 5, model, seed=11)
    other = topokit.null_graphs(g, 5, model, seed=12)
    assert all((x.adjacency != y.adjacency).nnz == 0 for x, y in zip(one, two))
    assert any((x.adjacency != y.adjacency).nnz for x, y in zip(one, other))
    assert one[0].nodes == g.nodes and not one[0].n_self_loops


# -- impossible requests ------------------------------------------------------------------------------
def test_rewiring_a_complete_graph_is_refused():
    complete = topokit.Graph(np.ones((5, 5)))
    with pytest.raises(ConstraintError, match="complete"):
        topokit.null_graphs(complete, 3, "degree")
    assert len(topokit.null_graphs(complete, 2, "erdos_renyi")) == 2  # the one graph of its size


def test_a_degree_sequence_with_no_switch_is_refused():
    star = np.zeros((5, 5))
    star[0, 1:] = 1  # every pair of edges shares the source: no switch exists
    with pytest.raises(ConstraintError, match="only the graph itself"):
        topokit.null_graphs(topokit.Graph(star), 3, "degree")


@pytest.mark.parametrize("kwargs, error, match", [
    ({"nulls": 0}, ConstraintError, "nulls must be"),
    ({"nulls": 2.5}, ConstraintError, "nulls must be"),
    ({"null_model": "configuration"}, UnknownNameError, "null model"),
    ({"null_model": "degree", "swaps_per_edge": 0}, ConstraintError, "swaps_per_edge"),
    ({"null_model": "degree", "swaps_per_edge": 1e6}, ConstraintError, "swaps_per_edge must be .* <= 1000"),
    ({"null_model": "degree", "accepted_per_edge": -1}, ConstraintError, "accepted_per_edge must be"),
])
def test_bad_requests(kwargs, error, match):
    g = topokit.Graph(random_adjacency(8, 0.4, 0).astype(float))
    with pytest.raises(error, match=match):
        topokit.null_graphs(g, **kwargs)


def test_edgeless_and_undirected_graphs_are_refused():
    with pytest.raises(ConstraintError, match="no edges"):
        topokit.null_graphs(topokit.Graph(np.eye(4)), 2)
    sym = random_adjacency(6, 0.5, 0)
    with pytest.raises(InvalidGraphError, match="undirected"):
        topokit.null_graphs(topokit.Graph((sym | sym.T).astype(float), directed=False), 2)


def test_a_chain_stopped_unmixed_at_the_cap_warns_and_says_so(monkeypatch):
    g = topokit.Graph(random_adjacency(10, 0.5, 0).astype(float))
    monkeypatch.setattr("topokit.nulls.MAX_SWAPS_PER_EDGE", 1)
    with pytest.warns(UserWarning, match="not mixed after 1 proposed"):
        prof = topokit.motif_profile(g, 4, "degree", swaps_per_edge=0.2)
    assert not prof.mixing.met and prof.mixing.accepted_per_edge_min < 5
    assert prof.mixing.proposed_per_edge == pytest.approx(1, rel=0.2)


# -- mixing ------------------------------------------------------------------------------------------
def motif_counts(a, count, seed, **kwargs):
    from topokit.motifs.census import census_counts
    from topokit.motifs.classes import CONNECTED

    return np.concatenate([census_counts(b.adjacency, include_disconnected=False)[:, list(CONNECTED)]
                           for b in null_batches(a, count, "degree_reciprocal", rng=np.random.default_rng(seed), **kwargs)])


def z_scores(x, reference):
    se = np.sqrt(x.var(axis=0) / len(x) + reference.var(axis=0) / len(reference))
    return (x.mean(axis=0) - reference.mean(axis=0))[se > 0] / se[se > 0]


def test_mixed_null_means_match_a_long_chain_and_an_unmixed_chain_does_not():
    """A dense graph with many reciprocal pairs (few switches accepted): the default criterion's null
    means agree with a chain run 5x longer within sampling error (13 motifs: sum of z^2 ~ chi^2(13)),
    while a fixed 2 proposals per edge (the old kind of stopping rule) are far off."""
    a = random_adjacency(10, 0.45, 1, mutual=0.6)
    reference = motif_counts(a, 600, 1, accepted_per_edge=25)
    mixed = motif_counts(a, 600, 2)
    unmixed = motif_counts(a, 600, 3, accepted_per_edge=0, swaps_per_edge=2)
    z = z_scores(mixed, reference)
    assert (z**2).sum() < len(z) + 4 * np.sqrt(2 * len(z)) and np.abs(z).max() < 3.5, z.round(2)
    assert (z_scores(unmixed, reference) ** 2).sum() > 100


@pytest.mark.parametrize("model", ["degree", "degree_reciprocal"])
def test_profile_reports_the_mixing_criterion_it_met(model):
    g = topokit.Graph(random_adjacency(12, 0.4, 2, mutual=0.5).astype(float))
    mix = topokit.motif_profile(g, 20, model, accepted_per_edge=3).mixing
    assert mix.met and mix.accepted_per_edge_min >= 3 and "3 accepted switches per edge" in mix.criterion
    assert mix.proposed_per_edge >= 10 and mix.accepted_per_edge_mean >= mix.accepted_per_edge_min
    exact = topokit.motif_profile(g, 5).mixing
    assert exact.met and np.isnan(exact.accepted_per_edge_min)
