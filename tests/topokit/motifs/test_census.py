"""The numbering table and the census, checked against networkx, igraph and hand-made graphs."""

from __future__ import annotations

import itertools

import igraph as ig
import networkx as nx
import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

import topokit
from topokit.errors import InvalidGraphError, UnknownNameError
from topokit.motifs import census as census_mod
from topokit.motifs.classes import MOTIFS, TRIADS, motif_class, motif_classes

# Milo et al. 2002 / mfinder: the IDs of the 13 connected directed triads, as published.
MILO_IDS = [6, 12, 14, 36, 38, 46, 74, 78, 98, 102, 108, 110, 238]


def nx_triad(edges) -> str:
    g = nx.DiGraph()
    g.add_nodes_from(range(3))
    g.add_edges_from(edges)
    (name,) = [k for k, v in nx.triadic_census(g).items() if v]
    return name


def mfinder_id(edges) -> int:
    a = np.zeros((3, 3), dtype=int)
    for s, t in edges:
        a[s, t] = 1
    return min(sum(int(a[p[i], p[j]]) << (3 * i + j) for i in range(3) for j in range(3))
               for p in itertools.permutations(range(3)))


def sporns_kotter_ids() -> dict[str, int]:
    """BCT's motif3 numbering (Sporns & Kötter 2004), rebuilt: rank the 13 connected classes by their
    sorted (out-degree, in-degree) label, then BCT's fixed relabelling."""
    labels = {}
    for bits in range(64):
        a = np.zeros((3, 3), dtype=int)
        a[~np.eye(3, dtype=bool)] = [(bits >> k) & 1 for k in range(6)]
        ko, ki = a.sum(1), a.sum(0)
        if not np.all(ko + ki):
            continue
        labels[nx_triad(list(zip(*np.nonzero(a))))] = tuple(sorted(zip(ko.tolist(), ki.tolist())))
    ranked = sorted(set(labels.values()))
    relabel = {1: 3, 3: 6, 4: 1, 6: 11, 7: 4, 8: 7, 11: 8}
    return {name: relabel.get(ranked.index(lab) + 1, ranked.index(lab) + 1) for name, lab in labels.items()}


def graph_of(edges, n=3, **kw) -> topokit.Graph:
    a = np.zeros((n, n))
    for s, t in edges:
        a[s, t] = 1
    return topokit.Graph(a, **kw)


# -- the numbering table ------------------------------------------------------------------------
def test_table_edges_are_the_named_class_in_networkx_and_igraph():
    for t in TRIADS:
        assert nx_triad(t.edges) == t.name
        assert ig.Graph(n=3, edges=list(t.edges), directed=True).isoclass() == t.igraph_isoclass


def test_milo_ids_and_numbers():
    for t in TRIADS:
        assert mfinder_id(t.edges) == t.milo_id
    assert [m.milo_id for m in MOTIFS] == MILO_IDS
    assert [m.number for m in MOTIFS] == list(range(1, 14))
    assert motif_class(5).name == "030T" and motif_class(9).name == "030C"  # feed-forward loop, 3-cycle


def test_sporns_kotter_ids_match_the_bct_construction():
    expected = sporns_kotter_ids()
    assert {t.name: t.sporns_kotter_id for t in MOTIFS} == expected
    assert expected["201"] == 9 and expected["300"] == 13 and expected["030T"] == 5


def test_motif_class_lookup_and_table():
    assert motif_class("030t") is motif_class(5) is motif_class("milo:38") is motif_class("sk:5")
    assert motif_class("sk:9").name == "201"
    with pytest.raises(UnknownNameError, match="did you mean"):
        motif_class("030X")
    table = motif_classes()
    assert len(table) == 16 and table.number.iloc[:13].tolist() == list(range(1, 14))
    assert table.number.isna().sum() == 3


def test_plot_motif_classes_draws(tmp_path):
    import matplotlib

    matplotlib.use("Agg")
    ax = topokit.plot_motif_classes(include_disconnected=True, highlight=(5, 9))
    ax.figure.savefig(tmp_path / "classes.png")
    assert len(ax.patches) == 16 * 3  # three nodes per class


# -- hand-made graphs ---------------------------------------------------------------------------
@pytest.mark.parametrize("edges, number", [
    ([(0, 1), (1, 2), (0, 2)], 5),  # feed-forward loop
    ([(0, 1), (1, 2), (2, 0)], 9),  # 3-cycle
    ([(0, 1), (1, 0), (1, 2)], 3),  # mutual pair, the pair's node sends: 111U
    ([(0, 1), (1, 0), (2, 1)], 7),  # mutual pair, the pair's node receives: 111D
    ([(0, 1), (1, 0), (1, 2), (2, 1)], 8),  # two mutual pairs: 201
    ([(0, 1), (0, 2)], 1),  # out-star
    ([(1, 0), (2, 0)], 4),  # in-star
])
def test_single_triads_give_exactly_their_class(edges, number):
    counts = topokit.motif_census(graph_of(edges)).counts
    assert counts.tolist() == [int(k == number) for k in range(1, 14)]


def test_disconnected_classes_on_request_and_self_loops_ignored():
    g = graph_of([(0, 1), (1, 0), (0, 0), (3, 3)], n=4)  # mutual pair plus two isolated nodes, loops
    c = topokit.motif_census(g, include_disconnected=True)
    assert [t.name for t in c.classes[13:]] == ["003", "012", "102"]
    assert c["102"] == 2 and c["003"] == 2 and c["012"] == 0 and c.n_connected == 0
    assert c.counts[:13].sum() == 0 and np.isnan(c.frequency).all()
    assert c.n_edges == 2
    frame = c.to_frame()
    assert frame["count"].sum() == 4  # C(4, 3) triads


# -- against networkx on random graphs ------------------------------------------------------------
@st.composite
def directed_matrices(draw):
    n = draw(st.integers(3, 11))
    p = draw(st.floats(0.0, 1.0))
    seed = draw(st.integers(0, 2**32 - 1))
    rng = np.random.default_rng(seed)
    a = rng.random((n, n)) < p
    return a


@settings(max_examples=120, deadline=None)
@given(directed_matrices())
def test_census_equals_networkx_triadic_census(a):
    g = topokit.Graph(a.astype(float))
    ours = topokit.motif_census(g, include_disconnected=True)
    nxg = nx.DiGraph()
    nxg.add_nodes_from(range(len(a)))
    nxg.add_edges_from((s, t) for s, t in zip(*np.nonzero(a)) if s != t)
    ref = nx.triadic_census(nxg)
    assert {t.name: int(c) for t, c in zip(ours.classes, ours.counts)} == ref
    assert np.array_equal(census_mod.igraph_census(a), [ref[t.name] for t in TRIADS])


def test_batched_dense_census_equals_one_by_one():
    rng = np.random.default_rng(3)
    batch = rng.random((7, 15, 15)) < 0.4
    together = census_mod.dense_census(batch)
    assert np.array_equal(together, np.stack([census_mod.igraph_census(x) for x in batch]))


def test_large_graphs_go_through_igraph(monkeypatch):
    rng = np.random.default_rng(4)
    a = rng.random((12, 12)) < 0.3
    expected = topokit.motif_census(topokit.Graph(a.astype(float))).counts
    monkeypatch.setattr(census_mod, "DENSE_LIMIT", 5)
    monkeypatch.setattr(census_mod, "dense_census", None)  # would raise if the dense route were taken
    assert np.array_equal(topokit.motif_census(topokit.Graph(a.astype(float))).counts, expected)


# -- bad input ----------------------------------------------------------------------------------
def test_undirected_graph_is_refused_with_a_hint():
    g = graph_of([(0, 1), (1, 0), (1, 2), (2, 1)], directed=False)
    with pytest.raises(InvalidGraphError, match="directed=True"):
        topokit.motif_census(g)


def test_fewer_than_three_nodes_is_refused():
    with pytest.raises(InvalidGraphError, match="at least 3 nodes"):
        topokit.motif_census(graph_of([(0, 1)], n=2))


def test_graph_like_input_goes_through_as_graph_and_the_rest_is_refused():
    full = topokit.motif_census(np.ones((3, 3)))  # a numpy matrix is a graph: the complete triad
    assert full.counts.sum() == 1 and full.counts[-1] == 1
    with pytest.raises(InvalidGraphError, match="cannot make a graph from str"):
        topokit.motif_census("not a graph")
