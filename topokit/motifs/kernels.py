"""Compiled kernels of the motif nulls (numba): the switch chains, one per null on its own random
stream, and the bit-parallel triad census, both spread over the cores with ``prange``.

Every null is a sequential switch chain with its own xoshiro256** stream, seeded from one number
the caller draws per null: a null's graph depends on its seed only, never on the thread that ran
it, so the results are the same bit for bit for any numba thread count (``numba.set_num_threads``).

Census: an adjacency is held as bit rows (out- and in-neighbours, 64 nodes a word). For a pair
i < j, the nodes k > j fall in 16 patterns of the four cells i->k, k->i, j->k, k->j; the counts of
the 15 intersections of the four bit rows (popcounts) give the 16 pattern counts by Moebius
inversion, and the pattern with the dyad i-j names the class of each triple. O(n^3 / 64) words.

The incremental census (:func:`toggle_cell`) updates the 16 counts when one cell flips: only the
n - 2 triads {i, j, k} change, counted by the same 16 patterns over all k. It is exact (tested
against a recount) but costs O(n / 64) words per flipped cell, four (eight) flips per accepted
switch, against one O(n^3 / 64) recount at the end of a chain: with the mixing criterion's
thousands of accepted switches per null, the recount is the faster (``bench.motifs`` measures
both), and it is what the nulls use.
"""

from __future__ import annotations

import numba
import numpy as np
from llvmlite import ir
from numba import types
from numba.extending import intrinsic

_ALL = np.uint64(0xFFFFFFFFFFFFFFFF)


@intrinsic
def _popcount(typingctx, x):
    sig = types.int64(types.uint64)

    def codegen(context, builder, signature, args):
        fn = builder.module.declare_intrinsic("llvm.ctpop", [ir.IntType(64)])
        return builder.call(fn, args)

    return sig, codegen


# -- random streams: splitmix64 seeding, xoshiro256** ---------------------------------------------------
@numba.njit(cache=True, inline="always")
def _rotl(x, k):
    return (x << np.uint64(k)) | (x >> np.uint64(64 - k))


@numba.njit(cache=True)
def seed_state(seed):
    """The 4-word xoshiro256** state of one stream, from a 64-bit seed by splitmix64."""
    state = np.empty(4, np.uint64)
    z = np.uint64(seed)
    for i in range(4):
        z = z + np.uint64(0x9E3779B97F4A7C15)
        x = z
        x = (x ^ (x >> np.uint64(30))) * np.uint64(0xBF58476D1CE4E5B9)
        x = (x ^ (x >> np.uint64(27))) * np.uint64(0x94D049BB133111EB)
        state[i] = x ^ (x >> np.uint64(31))
    return state


@numba.njit(cache=True, inline="always")
def _step(s0, s1, s2, s3):
    """xoshiro256** on a state held in locals (registers): the draw and the next state."""
    result = _rotl(s1 * np.uint64(5), 7) * np.uint64(9)
    t = s1 << np.uint64(17)
    s2 ^= s0
    s3 ^= s1
    s1 ^= s2
    s0 ^= s3
    s2 ^= t
    s3 = _rotl(s3, 45)
    return result, s0, s1, s2, s3


@numba.njit(cache=True, inline="always")
def _unit(r):
    return np.float64(r >> np.uint64(11)) * (1.0 / 9007199254740992.0)


@numba.njit(cache=True, inline="always")
def _slots(r, k):
    """Two distinct uniform slots in [0, k), k < 2**31, from one draw (32 bits each, multiply-shift)."""
    p1 = np.int64(((r >> np.uint64(32)) * np.uint64(k)) >> np.uint64(32))
    p2 = np.int64(((r & np.uint64(0xFFFFFFFF)) * np.uint64(k - 1)) >> np.uint64(32))
    if p2 >= p1:
        p2 += 1
    return p1, p2


# -- bit rows and pattern counts ----------------------------------------------------------------------
@numba.njit(cache=True)
def bit_rows(adj):
    """Out- and in-neighbour bit rows ``(n, words)`` of a 0/1 adjacency (diagonal ignored)."""
    n = adj.shape[0]
    words = (n + 63) // 64
    out = np.zeros((n, words), np.uint64)
    inn = np.zeros((n, words), np.uint64)
    for i in range(n):
        for j in range(n):
            if i != j and adj[i, j]:
                out[i, j >> 6] |= np.uint64(1) << np.uint64(j & 63)
                inn[j, i >> 6] |= np.uint64(1) << np.uint64(i & 63)
    return out, inn


@numba.njit(cache=True, inline="always")
def _patterns(out, inn, i, j, w0, mask0, drop_i, drop_j, total, s):
    """s[p] = how many k (words w0.., the first masked by mask0, bits drop_i / drop_j cleared when >= 0)
    have exactly the pattern p = (i->k) | (k->i) << 1 | (j->k) << 2 | (k->j) << 3; ``total`` = their number."""
    for t in range(16):
        s[t] = 0
    words = out.shape[1]
    for w in range(w0, words):
        mask = mask0 if w == w0 else _ALL
        if drop_i >= 0 and w == (drop_i >> 6):
            mask &= ~(np.uint64(1) << np.uint64(drop_i & 63))
        if drop_j >= 0 and w == (drop_j >> 6):
            mask &= ~(np.uint64(1) << np.uint64(drop_j & 63))
        v0 = out[i, w] & mask
        v1 = inn[i, w] & mask
        v2 = out[j, w] & mask
        v3 = inn[j, w] & mask
        v01 = v0 & v1
        v02 = v0 & v2
        v12 = v1 & v2
        v012 = v01 & v2
        s[1] += _popcount(v0)
        s[2] += _popcount(v1)
        s[3] += _popcount(v01)
        s[4] += _popcount(v2)
        s[5] += _popcount(v02)
        s[6] += _popcount(v12)
        s[7] += _popcount(v012)
        s[8] += _popcount(v3)
        s[9] += _popcount(v0 & v3)
        s[10] += _popcount(v1 & v3)
        s[11] += _popcount(v01 & v3)
        s[12] += _popcount(v2 & v3)
        s[13] += _popcount(v02 & v3)
        s[14] += _popcount(v12 & v3)
        s[15] += _popcount(v012 & v3)
    s[0] = total
    for b in range(4):  # superset Moebius inversion: "all bits of p set" -> "exactly p"
        bit = 1 << b
        for t in range(16):
            if not t & bit:
                s[t] -= s[t | bit]


@numba.njit(cache=True)
def census_one(adj, table, counts):
    """Add the 16 triad counts (census order, by ``table`` of the 64 cell codes) of one adjacency."""
    n = adj.shape[0]
    out, inn = bit_rows(adj)
    s = np.empty(16, np.int64)
    for i in range(n):
        for j in range(i + 1, n):
            k0 = j + 1
            if k0 >= n:
                continue
            d = (1 if adj[i, j] else 0) | (2 if adj[j, i] else 0)
            _patterns(out, inn, i, j, k0 >> 6, _ALL << np.uint64(k0 & 63), -1, -1, n - k0, s)
            for p in range(16):
                if s[p]:
                    counts[table[d | (p << 2)]] += s[p]


@numba.njit(cache=True, parallel=True)
def census_batch(adjacency, table):
    """``(b, 16)`` triad counts of a batch ``(b, n, n)``, one null per prange iteration."""
    b = adjacency.shape[0]
    counts = np.zeros((b, 16), np.int64)
    for q in numba.prange(b):
        census_one(adjacency[q], table, counts[q])
    return counts


@numba.njit(cache=True)
def toggle_cell(i, j, out, inn, counts, table, s):
    """Flip cell i -> j of the bit rows and move the n - 2 triads {i, j, k} to their new classes."""
    n = out.shape[0]
    bit_j = np.uint64(1) << np.uint64(j & 63)
    bit_i = np.uint64(1) << np.uint64(i & 63)
    old = (1 if out[i, j >> 6] & bit_j else 0) | (2 if out[j, i >> 6] & bit_i else 0)
    new = old ^ 1
    _patterns(out, inn, i, j, 0, _ALL, i, j, n - 2, s)
    for p in range(16):
        if s[p]:
            counts[table[old | (p << 2)]] -= s[p]
            counts[table[new | (p << 2)]] += s[p]
    out[i, j >> 6] ^= bit_j
    inn[j, i >> 6] ^= bit_i


# -- switch chains ------------------------------------------------------------------------------------
@numba.njit(cache=True, inline="always")
def _set(a, x, y, value, incremental, out, inn, counts, table, s):
    """Set cell x -> y of ``a`` (incremental: also flip the bit rows and move the triads {x, y, k})."""
    a[x, y] = value
    if incremental:
        toggle_cell(x, y, out, inn, counts, table, s)


@numba.njit(cache=True)
def _chain(a, xs, ys, mx, my, reciprocal, share_single, least, most, accepted_per_edge, state,
           incremental, out, inn, counts, table):
    """One null: switches on ``a`` (bool n x n, in place; incremental: its bit rows and census too) and
    its edge lists until the mixing criterion (checked every m proposals after the first ``least``), or
    ``most`` proposals, or 10 per edge without one accepted (the degree sequence admits no switch).
    Returns proposed,
    accepted singles, accepted mutual pairs, whether the criterion was met."""
    ns, nm = len(xs), len(mx)
    has_s, has_m = ns >= 2, nm >= 2
    m = ns + 2 * nm
    s = np.empty(16, np.int64)
    proposed, acc_s, acc_m, prop_s = 0, 0, 0, 0
    while True:
        met = (not has_s or acc_s >= accepted_per_edge * ns) and (not has_m or acc_m >= accepted_per_edge * nm)
        idle = acc_s + acc_m == 0 and proposed >= min(most, max(least, 10 * m))  # nothing moves: give up
        if proposed >= least and (met or idle or proposed >= most):
            return proposed, acc_s, acc_m, met
        if proposed == least and has_s and has_m and acc_s > 0 and acc_m > 0:
            # from here on, propose each kind in proportion to the proposals it needs (its items over its
            # acceptance so far), so that both kinds meet the criterion together; a fixed mixture again
            need_s = ns * prop_s / acc_s
            need_m = nm * (proposed - prop_s) / acc_m
            share_single = need_s / (need_s + need_m)
        chunk = least - proposed if proposed < least else min(m, most - proposed)
        s0, s1, s2, s3 = state[0], state[1], state[2], state[3]
        for _ in range(chunk):
            single = has_s
            if has_s and has_m:
                r, s0, s1, s2, s3 = _step(s0, s1, s2, s3)
                single = _unit(r) < share_single
            if single:
                prop_s += 1
                r, s0, s1, s2, s3 = _step(s0, s1, s2, s3)
                p1, p2 = _slots(r, ns)
                x, y, u, v = xs[p1], ys[p1], xs[p2], ys[p2]  # x -> y, u -> v  becomes  x -> v, u -> y
                if x == v or u == y or a[x, v] or a[u, y]:
                    continue
                if reciprocal and (a[v, x] or a[y, u]):
                    continue
                _set(a, x, y, False, incremental, out, inn, counts, table, s)
                _set(a, u, v, False, incremental, out, inn, counts, table, s)
                _set(a, x, v, True, incremental, out, inn, counts, table, s)
                _set(a, u, y, True, incremental, out, inn, counts, table, s)
                ys[p1], ys[p2] = v, y
                acc_s += 1
            else:
                r, s0, s1, s2, s3 = _step(s0, s1, s2, s3)
                p1, p2 = _slots(r, nm)
                x, y, u, v = mx[p1], my[p1], mx[p2], my[p2]
                r, s0, s1, s2, s3 = _step(s0, s1, s2, s3)
                if _unit(r) < 0.5:  # {x,y},{u,v} -> {x,u},{y,v}
                    w1, z1, w2, z2 = x, u, y, v
                else:  # -> {x,v},{u,y}
                    w1, z1, w2, z2 = x, v, u, y
                if w1 == z1 or w2 == z2 or a[w1, z1] or a[z1, w1] or a[w2, z2] or a[z2, w2]:
                    continue
                _set(a, x, y, False, incremental, out, inn, counts, table, s)
                _set(a, y, x, False, incremental, out, inn, counts, table, s)
                _set(a, u, v, False, incremental, out, inn, counts, table, s)
                _set(a, v, u, False, incremental, out, inn, counts, table, s)
                _set(a, w1, z1, True, incremental, out, inn, counts, table, s)
                _set(a, z1, w1, True, incremental, out, inn, counts, table, s)
                _set(a, w2, z2, True, incremental, out, inn, counts, table, s)
                _set(a, z2, w2, True, incremental, out, inn, counts, table, s)
                mx[p1], my[p1], mx[p2], my[p2] = w1, z1, w2, z2
                acc_m += 1
        state[0], state[1], state[2], state[3] = s0, s1, s2, s3
        proposed += chunk


@numba.njit(cache=True, parallel=True)
def switch_batch(adj, xs, ys, mx, my, reciprocal, share_single, least, most, accepted_per_edge, seeds,
                 incremental, table):
    """``len(seeds)`` nulls of ``adj``, each its own chain on its own stream (any thread count, same
    bits). Returns the adjacencies ``(b, n, n)``, proposed, accepted singles and mutual pairs, met, and
    (``incremental``) the census kept up to date along the chain, else zeros."""
    b, n = len(seeds), adj.shape[0]
    adjacency = np.empty((b, n, n), np.bool_)
    proposed = np.zeros(b, np.int64)
    acc_s = np.zeros(b, np.int64)
    acc_m = np.zeros(b, np.int64)
    met = np.zeros(b, np.bool_)
    counts = np.zeros((b, 16), np.int64)
    for q in numba.prange(b):
        a = adjacency[q]
        a[:, :] = adj
        state = seed_state(seeds[q])
        if incremental:
            out, inn = bit_rows(adj)
            census_one(adj, table, counts[q])
        else:
            out = np.zeros((1, 1), np.uint64)
            inn = np.zeros((1, 1), np.uint64)
        p, s_acc, m_acc, ok = _chain(a, xs.copy(), ys.copy(), mx.copy(), my.copy(), reciprocal, share_single,
                                     least, most, accepted_per_edge, state, incremental, out, inn, counts[q], table)
        proposed[q], acc_s[q], acc_m[q], met[q] = p, s_acc, m_acc, ok
    return adjacency, proposed, acc_s, acc_m, met, counts
