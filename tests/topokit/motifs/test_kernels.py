"""The compiled nulls and census: the same bits for any thread count, the chains equal to a plain
switch chain on the same draws, the bit census equal to the matrix census."""

from __future__ import annotations

import numba
import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

import topokit
from topokit import nulls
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


def reference_chain(a, reciprocal, seed, swaps_per_edge=10.0, accepted_per_edge=5.0):
    """The switch chain written out plainly (bool matrix, edge lists, a branch per rejection, the
    mixing criterion of topokit.nulls), on the kernels' random stream: the graph and counts it ends with."""
    a = a.copy()
    singles, mutual = _switch_lists(a, reciprocal)
    xs, ys = [int(e) >> 32 for e in singles], [int(e) & 0xFFFFFFFF for e in singles]
    mx, my = [int(e) >> 32 for e in mutual], [int(e) & 0xFFFFFFFF for e in mutual]
    ns, nm, m = len(xs), len(mx), len(xs) + 2 * len(mx)  # the edges that move
    least, most = int(np.ceil(swaps_per_edge * a.sum())), 1000 * int(a.sum())
    share = ns / (ns + 2 * nm)
    state = [np.uint64(w) for w in kernels.seed_state(np.uint64(seed))]

    def draw():
        r, *state[:] = (np.uint64(w) for w in kernels._step(*state))
        return r

    proposed = acc_s = acc_m = prop_s = 0
    while True:
        met = (ns < 2 or acc_s >= accepted_per_edge * ns) and (nm < 2 or acc_m >= accepted_per_edge * nm)
        idle = acc_s + acc_m == 0 and proposed >= min(most, max(least, 10 * m))
        if proposed >= least and (met or idle or proposed >= most):
            return a, proposed, acc_s, acc_m, met
        if proposed == least and ns >= 2 and nm >= 2 and acc_s and acc_m:
            need_s, need_m = ns * prop_s / acc_s, nm * (proposed - prop_s) / acc_m
            share = need_s / (need_s + need_m)
        chunk = least - proposed if proposed < least else min(m, most - proposed)
        for _ in range(chunk):
            single = ns >= 2 and (nm < 2 or kernels._unit(draw()) < share)
            if single:
                prop_s += 1
                p1, p2 = kernels._slots(draw(), ns)
                x, y, u, v = xs[p1], ys[p1], xs[p2], ys[p2]
                if x == v or u == y or a[x, v] or a[u, y] or (reciprocal and (a[v, x] or a[y, u])):
                    continue
                a[x, y] = a[u, v] = False
                a[x, v] = a[u, y] = True
                ys[p1], ys[p2] = v, y
                acc_s += 1
            else:
                p1, p2 = kernels._slots(draw(), nm)
                x, y, u, v = mx[p1], my[p1], mx[p2], my[p2]
                (w1, z1), (w2, z2) = ((x, u), (y, v)) if kernels._unit(draw()) < 0.5 else ((x, v), (u, y))
                if w1 == z1 or w2 == z2 or a[w1, z1] or a[z1, w1] or a[w2, z2] or a[z2, w2]:
                    continue
                a[x, y] = a[y, x] = a[u, v] = a[v, u] = False
                a[w1, z1] = a[z1, w1] = a[w2, z2] = a[z2, w2] = True
                mx[p1], my[p1], mx[p2], my[p2] = w1, z1, w2, z2
                acc_m += 1
        proposed += chunk


@settings(max_examples=25, deadline=None)
@given(n=st.integers(3, 12), p=st.floats(0.1, 0.8), mutual=st.floats(0, 1), reciprocal=st.booleans(),
       swaps=st.floats(0.5, 4), seed=st.integers(0, 2**32 - 1))
def test_compiled_chains_are_the_plain_chain_switch_for_switch(n, p, mutual, reciprocal, swaps, seed):
    """The branch-free bit-row chains end where the plain chain ends, on the same draws: the same
    graph, proposals, acceptances and criterion, for both kinds and the reciprocal test."""
    a = random_adjacency(n, p, seed, mutual)
    singles, mutual_pairs = _switch_lists(a, reciprocal)
    if not len(singles) and not len(mutual_pairs):
        return
    seeds = np.random.default_rng(seed).integers(0, 2**64, size=2, dtype=np.uint64)
    m = int(a.sum())
    share = len(singles) / (len(singles) + 2 * len(mutual_pairs))
    args = (a, singles, mutual_pairs, reciprocal, share, int(np.ceil(swaps * m)), 1000 * m, 5.0, seeds,
            census_mod.triad_table())
    got = kernels.switch_batch(*args, False, 2)
    for q, s in enumerate(seeds):
        want = reference_chain(a, reciprocal, s, swaps)
        assert np.array_equal(got[0][q], want[0])
        assert [int(x[q]) for x in got[2:5]] == list(want[1:4]) and bool(got[5][q]) == want[4]
    counted = kernels.switch_batch(*args, True, 2)  # the census straight from each chain's bit rows
    assert np.array_equal(counted[1], census_mod.dense_census(got[0])) and counted[0].shape == (0, n, n)
    assert all(np.array_equal(x, y) for x, y in zip(got[2:], counted[2:]))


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
    singles, mutual = _switch_lists(a, True)
    m = int(a.sum())
    share = len(singles) / (len(singles) + 2 * len(mutual))
    out = kernels.switch_batch(a, singles, mutual, True, share, 10 * m, 1000 * m, 5.0, seeds[5:], census_mod.triad_table(),
                               False, 2)
    assert np.array_equal(out[0], big.adjacency[5:])


@settings(max_examples=20, deadline=None)
@given(n=st.integers(1, 200), p=st.floats(0, 1), seed=st.integers(0, 2**32 - 1))
def test_in_rows_are_the_transpose(n, p, seed):
    out, inn = kernels.bit_rows(random_adjacency(n, p, seed))
    assert np.array_equal(kernels.in_rows(out), inn)


@pytest.mark.parametrize("model", topokit.NULL_MODELS)
def test_census_batches_are_the_same_nulls_whatever_their_size(model, monkeypatch):
    """The census-only batches (sized by work) draw the nulls of the adjacency batches: one null a batch
    gives the same counts as the whole lot in one batch."""
    g = topokit.Graph(random_adjacency(20, 0.3, 2, mutual=0.4).astype(float))
    whole = topokit.motif_profile(g, 30, model, seed=1)
    monkeypatch.setattr(nulls, "BATCH_PROPOSALS", 1)
    monkeypatch.setattr(nulls, "BATCH_CELLS", 1)
    assert np.array_equal(topokit.motif_profile(g, 30, model, seed=1).null_counts, whole.null_counts)
