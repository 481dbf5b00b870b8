"""The canonical Graph: hand-computed small cases and invariants checked against dense numpy."""

from __future__ import annotations

import numpy as np
import pytest
import scipy.sparse as sp
from hypothesis import given, settings
from hypothesis import strategies as st
from hypothesis.extra.numpy import arrays

from topokit import Graph
from topokit.errors import EmptyGraphError, InvalidGraphError, LabelMismatchError, UnknownNameError

# 0 -> 1 (2.0), 1 -> 0 (4.0), 1 -> 2 (1.0), 2 -> 2 (3.0)
SMALL = np.array([[0.0, 2.0, 0.0], [4.0, 0.0, 1.0], [0.0, 0.0, 3.0]])


@pytest.fixture
def small():
    return Graph(SMALL, nodes=("a", "b", "c"), roles=("sensory", "memory", "motor"), name="small")


def test_sizes(small):
    assert small.n_nodes == 3
    assert small.n_edges == 4
    assert small.n_self_loops == 1
    assert small.density == pytest.approx(4 / 9)
    assert repr(small) == "Graph('small', 3 nodes, 4 edges, directed)"


def test_edges_are_row_major(small):
    src, dst, w = small.edges()
    assert src.tolist() == [0, 1, 1, 2]
    assert dst.tolist() == [1, 0, 2, 2]
    assert w.tolist() == [2.0, 4.0, 1.0, 3.0]


def test_lookup(small):
    assert small.weight("b", "a") == 4.0 and small.weight("a", "c") == 0.0
    assert small.index("c") == 2
    assert small.role_of("b") == "memory"
    with pytest.raises(UnknownNameError, match="'a'"):
        small.index("A")


def test_subgraph_keeps_the_given_order(small):
    sub = small.subgraph(["c", "b"])
    assert sub.nodes == ("c", "b") and sub.roles == ("motor", "memory")
    np.testing.assert_array_equal(sub.adjacency.toarray(), [[3.0, 0.0], [1.0, 0.0]])


def test_without_self_loops(small):
    g = small.without_self_loops()
    assert g.n_self_loops == 0 and g.n_edges == 3
    assert g.adjacency.nnz == 3  # no stored zeros left behind


@pytest.mark.parametrize("combine, expected_ab", [("max", 4.0), ("sum", 6.0), ("mean", 3.0)])
def test_to_undirected(small, combine, expected_ab):
    u = small.to_undirected(combine)
    a = u.adjacency.toarray()
    assert not u.directed
    assert a[0, 1] == a[1, 0] == expected_ab
    assert a[1, 2] == a[2, 1] == 1.0  # a one-way edge keeps its weight under every rule
    assert a[2, 2] == 3.0  # a self-loop is never doubled
    assert u.n_edges == 3
    src, dst, _ = u.edges()
    assert (src <= dst).all() and len(src) == 3


def test_sparse_input_and_zero_cells_are_dropped():
    m = sp.csr_array((np.array([0.0, 5.0]), (np.array([0, 1]), np.array([1, 0]))), shape=(2, 2))
    g = Graph(m)
    assert g.n_edges == 1 and g.nodes == ("0", "1")


def test_with_roles(small):
    g = small.with_roles({"a": "other", "b": "other", "c": "sensory"})
    assert g.roles == ("other", "other", "sensory")
    with pytest.raises(LabelMismatchError, match="no role given"):
        small.with_roles({"a": "other"})


def test_require_edges():
    with pytest.raises(EmptyGraphError, match="at least 1 edge"):
        Graph(np.zeros((3, 3))).require_edges()


def test_bad_graphs():
    with pytest.raises(LabelMismatchError, match="unique"):
        Graph(np.eye(2), nodes=("x", "x"))
    with pytest.raises(LabelMismatchError, match="node 1 is ' '"):  # a blank name cannot be written or looked up
        Graph(np.eye(2), nodes=("x", " "))
    with pytest.raises(UnknownNameError, match="role 'input'"):
        Graph(np.eye(2), roles=("input", "motor"))
    with pytest.raises(InvalidGraphError, match="symmetric"):
        Graph(SMALL, directed=False)
    with pytest.raises(InvalidGraphError, match="2-D"):
        Graph(np.ones(3))
    with pytest.raises(InvalidGraphError, match="numeric"):
        Graph([["a", "b"], ["c", "d"]])


weights = arrays(np.float64, st.tuples(st.integers(1, 7), st.just(1)).map(lambda s: (s[0], s[0])),
                 elements=st.one_of(st.just(0.0), st.floats(0.001, 100.0)))


@settings(max_examples=60, deadline=None)
@given(weights)
def test_edges_rebuild_the_matrix(m):
    g = Graph(m)
    src, dst, w = g.edges()
    rebuilt = np.zeros_like(m)
    rebuilt[src, dst] = w
    np.testing.assert_array_equal(rebuilt, m)
    assert g.n_edges == np.count_nonzero(m)
    assert g.density == pytest.approx(np.count_nonzero(m) / m.size)


@settings(max_examples=60, deadline=None)
@given(weights)
def test_to_undirected_matches_a_dense_reference(m):
    u = Graph(m).to_undirected("max").adjacency.toarray()
    np.testing.assert_array_equal(u, np.maximum(m, m.T))
    s = Graph(m).to_undirected("sum").adjacency.toarray()
    ref = m + m.T
    np.fill_diagonal(ref, np.diag(m))
    np.testing.assert_allclose(s, ref)
    count = (m > 0).astype(float) + (m.T > 0)
    mean = np.divide(m + m.T, count, out=np.zeros_like(m), where=count > 0)
    np.fill_diagonal(mean, np.diag(m))
    np.testing.assert_allclose(Graph(m).to_undirected("mean").adjacency.toarray(), mean)
    n_pairs = np.count_nonzero(np.triu(np.maximum(m, m.T)))
    assert Graph(m).to_undirected().n_edges == n_pairs
