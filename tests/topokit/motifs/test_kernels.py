"""The compiled nulls and census: the same bits for any thread count, and the census kept switch by
switch equal to a recount (and to igraph's) after random switch sequences."""

from __future__ import annotations

import numba
import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

import topokit
from topokit.motifs import census as census_mod
from topokit.motifs import kernels
from topokit.nulls import _switch_lists, _switched


def random_adjacency(n, p, seed, mutual=0.0):
    rng = np.random.default_rng(seed)
    a = rng.random((n, n)) < p
    a |= (rng.random((n, n)) < mutual) & a.T
    np.fill_diagonal(a, False)
    return a


@pytest.fixture
def threads():
    before = numba.get_num_threads()
    yield
    numba.set_num_threads(before)


@pytest.mark.skipif(numba.config.NUMBA_NUM_THREADS < 2, reason="numba has one thread here")
@pytest.mark.parametrize("model", topokit.NULL_MODELS)
def test_one_and_two_threads_give_the_same_bits(model, threads):
    g = topokit.Graph(random_adjacency(30, 0.3, 4, mutual=0.5).astype(float), name="g")
    runs = {}
    for count in (1, 2):
        numba.set_num_threads(count)
        runs[count] = (topokit.motif_profile(g, 64, model, seed=9), topokit.null_graphs(g, 64, model, seed=9))
    (p1, n1), (p2, n2) = runs[1], runs[2]
    assert np.array_equal(p1.null_counts, p2.null_counts)
    assert np.array_equal(p1.z, p2.z, equal_nan=True) and np.array_equal(p1.p, p2.p)
    assert p1.mixing == p2.mixing
    assert all((x.adjacency != y.adjacency).nnz == 0 for x, y in zip(n1, n2))


@settings(max_examples=40, deadline=None)
@given(n=st.integers(3, 24), p=st.floats(0.05, 0.7), mutual=st.floats(0, 1), reciprocal=st.booleans(),
       swaps=st.floats(0.5, 4), seed=st.integers(0, 2**32 - 1))
def test_incremental_census_equals_a_recount_after_random_switches(n, p, mutual, reciprocal, swaps, seed):
    a = random_adjacency(n, p, seed, mutual)
    if a.sum() < 2 or a.sum() == n * (n - 1):
        return
    try:
        batch = _switched(a, 3, reciprocal, swaps, 1, np.random.default_rng(seed), incremental=True)
    except topokit.ConstraintError:  # fewer than two edges of a kind
        return
    assert np.array_equal(batch.census, census_mod.dense_census(batch.adjacency))
    assert np.array_equal(batch.census, census_mod.bit_census(batch.adjacency))
    assert np.array_equal(batch.census[0], census_mod.igraph_census(batch.adjacency[0]))


@settings(max_examples=40, deadline=None)
@given(n=st.integers(3, 140), p=st.floats(0, 1), flips=st.integers(0, 60), seed=st.integers(0, 2**32 - 1))
def test_cell_by_cell_updates_equal_a_recount(n, p, flips, seed):
    """Any cell flips, not only switches (rows over several 64-bit words included)."""
    rng = np.random.default_rng(seed)
    a = random_adjacency(n, p, seed)
    out, inn = kernels.bit_rows(a)
    counts = census_mod.bit_census(a)[0]
    scratch = np.empty(16, np.int64)
    for _ in range(flips):
        i, j = rng.choice(n, 2, replace=False)
        kernels.toggle_cell(i, j, out, inn, counts, census_mod.triad_table(), scratch)
        a[i, j] = not a[i, j]
    assert np.array_equal(counts, census_mod.dense_census(a)[0])
    assert np.array_equal(kernels.bit_rows(a)[0], out) and np.array_equal(kernels.bit_rows(a)[1], inn)


@settings(max_examples=30, deadline=None)
@given(n=st.integers(3, 150), p=st.floats(0, 1), seed=st.integers(0, 2**32 - 1))
def test_bit_census_equals_the_matrix_census(n, p, seed):
    a = random_adjacency(n, p, seed, mutual=0.5)[None]
    assert np.array_equal(census_mod.bit_census(a), census_mod.dense_census(a))


def test_each_null_depends_on_its_own_seed_only():
    """A null's chain does not depend on the batch it runs in: the first nulls of a batch of 8 are the
    nulls of a batch of 3 from the same generator state, when the seeds drawn are the same."""
    a = random_adjacency(12, 0.35, 1, mutual=0.4)
    big = _switched(a, 8, True, 10, 5, np.random.default_rng(5))
    seeds = np.random.default_rng(5).integers(0, 2**64, size=8, dtype=np.uint64)
    xs, ys, mx, my = _switch_lists(a, True)
    m = int(a.sum())
    share = len(xs) / (len(xs) + 2 * len(mx))
    out = kernels.switch_batch(a, xs, ys, mx, my, True, share, 10 * m, 1000 * m, 5.0, seeds[5:], False,
                               census_mod.triad_table())
    assert np.array_equal(out[0], big.adjacency[5:])
