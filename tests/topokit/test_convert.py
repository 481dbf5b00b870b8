"""Adapters: numpy -> Graph -> networkx -> igraph -> numpy is the identity, checked with each
library's own matrix export as the independent reference."""

from __future__ import annotations

import igraph as ig
import networkx as nx
import numpy as np
import pytest
import scipy.sparse as sp
from hypothesis import given, settings
from hypothesis import strategies as st
from hypothesis.extra.numpy import arrays

from topokit import (
    Graph,
    as_graph,
    from_igraph,
    from_networkx,
    from_numpy,
    from_scipy,
    to_igraph,
    to_networkx,
    to_numpy,
    to_scipy,
)
from topokit.errors import InvalidGraphError


def round_trip(m, nodes=(), roles=None):
    g = from_numpy(m, nodes=nodes, roles=roles)
    h = from_networkx(to_networkx(g))
    k = from_igraph(to_igraph(h))
    return g, h, k


weights = st.integers(1, 8).flatmap(lambda n: arrays(
    np.float64, (n, n), elements=st.one_of(st.just(0.0), st.floats(1e-6, 1e6, allow_subnormal=False))))


@settings(max_examples=80, deadline=None)
@given(weights, st.data())
def test_round_trip_is_the_identity(m, data):
    n = len(m)
    roles = data.draw(st.lists(st.sampled_from(["sensory", "memory", "motor", "other"]), min_size=n, max_size=n))
    nodes = [f"r{i}" for i in range(n)]
    g, h, k = round_trip(m, nodes, roles)
    np.testing.assert_array_equal(to_numpy(k), m)
    assert k.nodes == tuple(nodes) and k.roles == tuple(roles)
    # each library's own view of the same graph
    np.testing.assert_array_equal(nx.to_numpy_array(to_networkx(g), nodelist=nodes), m)
    np.testing.assert_array_equal(np.array(to_igraph(h).get_adjacency(attribute="weight").data, dtype=float), m)


@settings(max_examples=60, deadline=None)
@given(weights)
def test_undirected_round_trip_is_the_identity(m):
    sym = np.maximum(m, m.T)
    g = from_numpy(sym, directed=False)
    h = from_networkx(to_networkx(g))
    k = from_igraph(to_igraph(h))
    assert not h.directed and not k.directed
    np.testing.assert_array_equal(to_numpy(k), sym)
    assert to_igraph(g).ecount() == to_networkx(g).number_of_edges() == np.count_nonzero(np.triu(sym))


def test_round_trip_of_a_hand_made_graph():
    m = np.array([[0, 1.5, 0], [0, 0, 2.0], [0.5, 0, 7.0]])
    _, _, k = round_trip(m, ("CP", "SNr", "MOp"))
    np.testing.assert_array_equal(to_numpy(k), m)
    assert k.weight("MOp", "MOp") == 7.0 and k.weight("CP", "SNr") == 1.5


def test_scipy_round_trip_and_copy():
    m = sp.random_array((6, 6), density=0.4, random_state=0, format="csr")
    g = from_scipy(m)
    out = to_scipy(g)
    np.testing.assert_array_equal(out.toarray(), m.toarray())
    out.data[:] = -1.0
    assert (g.adjacency.data > 0).all()  # the graph's matrix is not shared


def test_undirected_libraries():
    nxg = nx.Graph()
    nxg.add_edge("a", "b", weight=2.0)
    nxg.add_edge("b", "b", weight=1.0)
    g = from_networkx(nxg)
    assert not g.directed and g.n_edges == 2
    np.testing.assert_array_equal(to_numpy(g), [[0, 2.0], [2.0, 1.0]])
    igg = ig.Graph(n=3, edges=[(0, 1), (1, 2)], directed=False)
    igg.es["weight"] = [3.0, 4.0]
    h = from_igraph(igg)
    np.testing.assert_array_equal(to_numpy(h), [[0, 3, 0], [3, 0, 4], [0, 4, 0]])
    back = from_igraph(to_igraph(h))
    np.testing.assert_array_equal(to_numpy(back), to_numpy(h))


def test_missing_weights_count_as_one():
    g = from_networkx(nx.DiGraph([(1, 2), (2, 3)]))
    assert g.nodes == ("1", "2", "3")
    np.testing.assert_array_equal(to_numpy(g), [[0, 1, 0], [0, 0, 1], [0, 0, 0]])
    assert to_numpy(from_igraph(ig.Graph(n=2, edges=[(1, 0)], directed=True))).tolist() == [[0, 0], [1, 0]]


def test_multi_edges_are_refused():
    with pytest.raises(InvalidGraphError, match="simplify"):
        from_igraph(ig.Graph(n=2, edges=[(0, 1), (0, 1)], directed=True))
    with pytest.raises(InvalidGraphError, match="multi-edges"):
        from_networkx(nx.MultiDiGraph([(0, 1), (0, 1)]))


def test_as_graph_dispatch():
    m = np.array([[0, 1.0], [0, 0]])
    for obj in (m, m.tolist(), sp.csr_array(m), nx.DiGraph(nx.from_numpy_array(m, create_using=nx.DiGraph)),
                to_igraph(Graph(m))):
        np.testing.assert_array_equal(to_numpy(as_graph(obj)), m)
    g = Graph(m)
    assert as_graph(g) is g
    with pytest.raises(InvalidGraphError, match="cannot make a graph from dict"):
        as_graph({"a": 1})
