"""The compiled kernels: single linkage by filter-Kruskal equals scipy's single linkage on the full
distance matrix at every height (also over many rounds), the similarities of the sparse-row path have
the bits of the dense path, and nothing depends on the numba thread count."""

from __future__ import annotations

from unittest import mock

import numba
import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from scipy.cluster.hierarchy import fcluster, linkage
from scipy.spatial.distance import squareform

from topokit import Graph
from topokit.linkcomm import LinkPairs, link_communities, link_similarities, select_links
from topokit.linkcomm.dendrogram import average_linkage, single_linkage
from topokit.linkcomm.similarity import DENSE_NODE_LIMIT

import atlas


def partitions(Z, heights):
    return [frozenset(frozenset(np.flatnonzero(lab == c).tolist()) for c in np.unique(lab))
            for lab in (fcluster(Z, t=h, criterion="distance") for h in heights)]


@settings(max_examples=40, deadline=None)
@given(m=st.integers(2, 30), density=st.floats(0.05, 1), values=st.sampled_from([4, 1000]),
       factor=st.sampled_from([1, 32]), seed=st.integers(0, 2**32 - 1))
def test_single_linkage_equals_scipy_on_the_full_matrix(m, density, values, factor, seed):
    rng = np.random.default_rng(seed)
    a, b = np.triu_indices(m, 1)
    keep = rng.random(len(a)) < density
    a, b = a[keep].astype(np.int32), b[keep].astype(np.int32)
    s = rng.integers(1, values + 1, len(a)) / values  # few distinct values: many exact ties
    with mock.patch("topokit.linkcomm.dendrogram.KRUSKAL_CANDIDATES", factor):
        Z = single_linkage(m, LinkPairs(a, b, s))
    S = np.zeros((m, m))
    S[a, b] = S[b, a] = s
    D = 1.0 - S
    np.fill_diagonal(D, 0.0)
    ref = linkage(squareform(D, checks=False), "single")
    assert np.allclose(np.sort(Z[:, 2]), np.sort(ref[:, 2]), atol=1e-12, rtol=0)
    heights = np.unique(np.r_[Z[:, 2], ref[:, 2]])
    assert partitions(Z, heights) == partitions(ref, heights)


@pytest.mark.skipif(numba.config.NUMBA_NUM_THREADS < 2, reason="numba has one thread here")
@pytest.mark.parametrize("linkage_", ["single", "average"])
@pytest.mark.parametrize("dense_nodes", [DENSE_NODE_LIMIT, 0])  # 0: the parallel sparse-row kernel
def test_one_and_two_threads_give_the_same_bits(linkage_, dense_nodes):
    g = atlas.presets.net46().to_graph()
    before = numba.get_num_threads()
    try:
        runs = []
        for threads in (1, 2):
            numba.set_num_threads(threads)
            with mock.patch("topokit.linkcomm.similarity.DENSE_NODE_LIMIT", dense_nodes):
                runs.append(link_communities(g, linkage=linkage_))
    finally:
        numba.set_num_threads(before)
    assert runs[0].dendrogram.tobytes() == runs[1].dendrogram.tobytes()
    assert runs[0].partition_density.tobytes() == runs[1].partition_density.tobytes()


@pytest.mark.parametrize("mode", ["directed", "linkcomm", "undirected"])
def test_sparse_row_similarities_have_the_dense_bits(mode):
    rng = np.random.default_rng(3)
    W = rng.random((60, 60)) * (rng.random((60, 60)) < 0.15)
    links = select_links(Graph(W), mode, self_loops=mode != "linkcomm")
    dense = link_similarities(links)
    with mock.patch("topokit.linkcomm.similarity.DENSE_NODE_LIMIT", 0):
        sparse = link_similarities(links)
    assert dense.s.tobytes() == sparse.s.tobytes() and np.array_equal(dense.a, sparse.a)


def _same_tree(Z1, Z2, every=50):
    """Same heights up to float noise and the same partition at every ``every``-th level."""
    assert np.allclose(Z1[:, 2], Z2[:, 2], atol=1e-12, rtol=0)
    heights = np.unique(np.round(Z1[:, 2], 12))[::every] + 1e-13
    assert partitions(Z1, heights) == partitions(Z2, heights)


def test_average_linkage_on_the_connectome_does_not_depend_on_the_phase_boundary():
    """linkcomm mode has exact ties among ~3500 clusters: the chain (used below 4096 clusters before
    issue 34) merged a cluster with its predecessor where the rounds merge it with the lower index,
    and the trees parted from height 0.803."""
    links = select_links(atlas.load_connectome().graph, "linkcomm")
    pairs = link_similarities(links)
    _same_tree(average_linkage(links.m, pairs, dense_limit=1024), average_linkage(links.m, pairs, dense_limit=4096))
