"""Compiled kernels of the motif nulls (numba): the switch chains, one per null on its own random
stream, and the bit-parallel triad census, both spread over the cores with ``prange``.

Every null is a sequential switch chain with its own xoshiro256** stream, seeded from one number
the caller draws per null: a null's graph depends on its seed only, never on the thread that ran
it, so the results are the same bit for bit for any numba thread count (``numba.set_num_threads``).
The threads take the nulls of a batch one at a time from an atomic counter (a work queue, not
prange's fixed blocks), so a thread that the system holds up on a shared machine leaves its share
to the other (callers run :func:`topokit._threads.prepare_parallel` first). For a motif profile each null is counted from its bit rows as soon as its chain ends
(``switch_batch(..., census=True)``): no adjacency is written and read back.

Chain: the graph is held as out-neighbour bit rows, flat (64 nodes a word: the connectome's 213
nodes fit 7 KB, in L1, where a bool matrix took 45 KB), and the items of each kind (edges x -> y,
mutual pairs {x, y}) packed as ``x << 32 | y``. A proposal is branch-free after its draws: the test
(no loop, no multi-edge) gives ok = 0 or 1 and every write is done whatever it is (a bit cleared by
``ok << bit``, an item kept or moved by ``ok * (new ^ old)``), so a rejection costs no mispredicted
branch; each kind has its own loop (no per-proposal test of which kinds exist), and flat indices
are unsigned (no negative-index wraparound). The draws are those of the straightforward chain,
one by one, so the nulls are the same graphs (tested against a plain-Python chain).

Census: for a pair i < j, the nodes k > j fall in 16 patterns of the four cells i->k, k->i, j->k,
k->j. The popcounts of the 15 intersections of the four bit rows count, per pattern p, the k
having at least the cells of p; these superset counts are summed over all pairs of the same dyad
(i->j, j->i) and turned into exact pattern counts by one Moebius inversion per dyad at the end
(the inversion is linear), and dyad and pattern name the class. O(n^3 / 64) words.

No incremental census: moving the n - 2 triads of each flipped cell was measured 5x slower than one
recount per null (``bench/results/motifs.json`` at 6d9fd29): the mixing criterion's >= 5 accepted
switches per edge flip 20 m cells of O(n / 64) words each, against a recount's ~n^3 / 384 words.
"""

from __future__ import annotations

import numba
import numpy as np
from llvmlite import ir
from numba import types
from numba.core import cgutils
from numba.extending import intrinsic

_LOW = (1 << 32) - 1


@intrinsic
def _popcount(typingctx, x):
    sig = types.int64(types.int64)

    def codegen(context, builder, signature, args):
        fn = builder.module.declare_intrinsic("llvm.ctpop", [ir.IntType(64)])
        return builder.call(fn, args)

    return sig, codegen


@intrinsic
def _take(typingctx, counter):
    """Atomically add 1 to ``counter[0]`` (an int64 array) and return its value before: the next null
    of a batch for whichever thread asks first."""
    sig = types.int64(counter)

    def codegen(context, builder, signature, args):
        aryty = signature.args[0]
        ary = context.make_array(aryty)(context, builder, args[0])
        ptr = cgutils.get_item_pointer(context, builder, aryty, ary, [context.get_constant(types.intp, 0)])
        return builder.atomic_rmw("add", ptr, context.get_constant(types.int64, 1), "monotonic")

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


# -- bit rows -----------------------------------------------------------------------------------------
@numba.njit(cache=True)
def bit_rows(adj):
    """Out- and in-neighbour bit rows ``(n, words)`` (int64, bit j & 63 of word j >> 6) of a 0/1
    adjacency, diagonal ignored."""
    n = adj.shape[0]
    words = (n + 63) // 64
    out = np.zeros((n, words), np.int64)
    inn = np.zeros((n, words), np.int64)
    for i in range(n):
        for j in range(n):
            if i != j and adj[i, j]:
                out[i, j >> 6] |= 1 << (j & 63)
                inn[j, i >> 6] |= 1 << (i & 63)
    return out, inn


@numba.njit(cache=True)
def in_rows(out):
    """The in-neighbour bit rows of the out-neighbour bit rows ``out`` (the transpose), set bit by set bit."""
    n, words = out.shape
    inn = np.zeros((n, words), np.int64)
    for i in range(n):
        bit = 1 << (i & 63)
        for w in range(words):
            word = out[i, w]
            while word:
                j = (w << 6) + _popcount((word & -word) - 1)  # the lowest set bit
                inn[j, i >> 6] |= bit
                word &= word - 1
    return inn


@numba.njit(cache=True, inline="always")
def _has(rows, x, y):
    return (rows[x, y >> 6] >> (y & 63)) & 1


@numba.njit(cache=True, inline="always")
def _word(words, x, y):
    """Index of the word of cell x -> y in flat bit rows (unsigned: no negative-index wraparound)."""
    return np.uint64(x * words + (y >> 6))


@numba.njit(cache=True, inline="always")
def _bit(flat, words, x, y):
    return (flat[_word(words, x, y)] >> (y & 63)) & 1


@numba.njit(cache=True, inline="always")
def _clear(flat, words, x, y, ok):
    flat[_word(words, x, y)] &= ~(ok << (y & 63))


@numba.njit(cache=True, inline="always")
def _fill(flat, words, x, y, ok):
    flat[_word(words, x, y)] |= ok << (y & 63)


# -- census -------------------------------------------------------------------------------------------
@numba.njit(cache=True)
def census_one(out, inn, table, counts):
    """Add the 16 triad counts (census order, by ``table`` of the 64 cell codes) of the graph of bit
    rows ``out``, ``inn`` to ``counts``."""
    n, words = out.shape
    sup = np.zeros((4, 16), np.int64)  # per dyad: pairs' superset pattern counts
    for i in range(n):
        for j in range(i + 1, n - 1):
            k0 = j + 1
            d = _has(out, i, j) | (_has(out, j, i) << 1)
            c1 = c2 = c3 = c4 = c5 = c6 = c7 = c8 = c9 = c10 = c11 = c12 = c13 = c14 = c15 = 0
            w0 = k0 >> 6
            mask = -1 << (k0 & 63)
            for w in range(w0, words):
                v0 = out[i, w] & mask
                v1 = inn[i, w] & mask
                v2 = out[j, w] & mask
                v3 = inn[j, w] & mask
                mask = -1
                v01 = v0 & v1
                v02 = v0 & v2
                v12 = v1 & v2
                v012 = v01 & v2
                c1 += _popcount(v0)
                c2 += _popcount(v1)
                c3 += _popcount(v01)
                c4 += _popcount(v2)
                c5 += _popcount(v02)
                c6 += _popcount(v12)
                c7 += _popcount(v012)
                c8 += _popcount(v3)
                c9 += _popcount(v0 & v3)
                c10 += _popcount(v1 & v3)
                c11 += _popcount(v01 & v3)
                c12 += _popcount(v2 & v3)
                c13 += _popcount(v02 & v3)
                c14 += _popcount(v12 & v3)
                c15 += _popcount(v012 & v3)
            s = sup[d]
            s[0] += n - k0
            s[1] += c1
            s[2] += c2
            s[3] += c3
            s[4] += c4
            s[5] += c5
            s[6] += c6
            s[7] += c7
            s[8] += c8
            s[9] += c9
            s[10] += c10
            s[11] += c11
            s[12] += c12
            s[13] += c13
            s[14] += c14
            s[15] += c15
    for d in range(4):
        s = sup[d]
        for b in range(4):  # superset Moebius inversion: "all bits of p set" -> "exactly p"
            bit = 1 << b
            for t in range(16):
                if not t & bit:
                    s[t] -= s[t | bit]
        for p in range(16):
            counts[table[d | (p << 2)]] += s[p]


@numba.njit(cache=True, parallel=True)
def census_batch(adjacency, table):
    """``(b, 16)`` triad counts of a batch ``(b, n, n)``, one graph per prange iteration."""
    b = adjacency.shape[0]
    counts = np.zeros((b, 16), np.int64)
    for q in numba.prange(b):
        out, inn = bit_rows(adjacency[q])
        census_one(out, inn, table, counts[q])
    return counts


# -- switch chains ------------------------------------------------------------------------------------
@numba.njit(cache=True, inline="always")
def _switch_single(flat, words, singles, r, reciprocal):
    """Propose x -> y, u -> v  becoming  x -> v, u -> y (two slots drawn from ``r``); returns 1 if done."""
    p1, p2 = _slots(r, len(singles))
    i1, i2 = np.uint64(p1), np.uint64(p2)
    e1, e2 = singles[i1], singles[i2]
    x, y, u, v = e1 >> 32, e1 & _LOW, e2 >> 32, e2 & _LOW
    bad = (x == v) | (u == y) | _bit(flat, words, x, v) | _bit(flat, words, u, y)
    if reciprocal:
        bad |= _bit(flat, words, v, x) | _bit(flat, words, y, u)
    ok = 1 - bad
    _clear(flat, words, x, y, ok)
    _clear(flat, words, u, v, ok)
    _fill(flat, words, x, v, ok)
    _fill(flat, words, u, y, ok)
    moved = ok * (y ^ v)
    singles[i1], singles[i2] = e1 ^ moved, e2 ^ moved
    return ok


@numba.njit(cache=True, inline="always")
def _switch_mutual(flat, words, mutual, r, r_across):
    """Propose {x,y}, {u,v}  becoming  {x,u}, {y,v} (``r_across`` < 1/2)  or  {x,v}, {u,y}; returns 1 if done."""
    p1, p2 = _slots(r, len(mutual))
    i1, i2 = np.uint64(p1), np.uint64(p2)
    e1, e2 = mutual[i1], mutual[i2]
    x, y, u, v = e1 >> 32, e1 & _LOW, e2 >> 32, e2 & _LOW
    across = _unit(r_across) < 0.5
    z1 = u if across else v
    w2 = y if across else u
    z2 = v if across else y
    bad = ((x == z1) | (w2 == z2) | _bit(flat, words, x, z1) | _bit(flat, words, z1, x)
           | _bit(flat, words, w2, z2) | _bit(flat, words, z2, w2))
    ok = 1 - bad
    for c0, c1 in ((x, y), (y, x), (u, v), (v, u)):
        _clear(flat, words, c0, c1, ok)
    for c0, c1 in ((x, z1), (z1, x), (w2, z2), (z2, w2)):
        _fill(flat, words, c0, c1, ok)
    mutual[i1] = e1 ^ (ok * (e1 ^ (x << 32 | z1)))
    mutual[i2] = e2 ^ (ok * (e2 ^ (w2 << 32 | z2)))
    return ok


@numba.njit(cache=True)
def _chain(flat, words, singles, mutual, reciprocal, share_single, least, most, accepted_per_edge, state):
    """One null: switches on the flat bit rows ``flat`` and the packed items ``singles`` (x -> y) and
    ``mutual`` ({x, y}), in place, until the mixing criterion (checked every m proposals after the
    first ``least``), or ``most`` proposals, or 10 per edge without one accepted (the degree sequence
    admits no switch). Returns proposed, accepted singles, accepted mutual pairs, whether the
    criterion was met."""
    ns, nm = len(singles), len(mutual)
    has_s, has_m = ns >= 2, nm >= 2
    m = ns + 2 * nm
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
        if has_s and has_m:  # each proposal: a draw for its kind, then that kind's switch
            for _ in range(chunk):
                r0, s0, s1, s2, s3 = _step(s0, s1, s2, s3)
                r, s0, s1, s2, s3 = _step(s0, s1, s2, s3)
                if _unit(r0) < share_single:
                    prop_s += 1
                    acc_s += _switch_single(flat, words, singles, r, reciprocal)
                else:
                    r2, s0, s1, s2, s3 = _step(s0, s1, s2, s3)
                    acc_m += _switch_mutual(flat, words, mutual, r, r2)
        elif has_s:
            prop_s += chunk
            for _ in range(chunk):
                r, s0, s1, s2, s3 = _step(s0, s1, s2, s3)
                acc_s += _switch_single(flat, words, singles, r, reciprocal)
        else:
            for _ in range(chunk):
                r, s0, s1, s2, s3 = _step(s0, s1, s2, s3)
                r2, s0, s1, s2, s3 = _step(s0, s1, s2, s3)
                acc_m += _switch_mutual(flat, words, mutual, r, r2)
        state[0], state[1], state[2], state[3] = s0, s1, s2, s3
        proposed += chunk


@numba.njit(cache=True, parallel=True)
def switch_batch(adj, singles, mutual, reciprocal, share_single, least, most, accepted_per_edge, seeds, table, census,
                 workers):
    """``len(seeds)`` nulls of ``adj`` (bool), each its own chain on its own stream (any thread count,
    same bits), from the packed items ``singles`` and ``mutual`` (int64 ``x << 32 | y``). Returns the
    adjacencies ``(b, n, n)`` or, with ``census``, the ``(b, 16)`` triad counts of each null straight
    from its bit rows (by ``table``; then the adjacencies are ``(0, n, n)``), and per null the
    proposals, accepted singles and mutual pairs, and whether the criterion was met.

    ``workers`` (the numba thread count) take the nulls one at a time, whichever is free first (an
    atomic counter), not in fixed blocks: a thread the system holds up, or a longer chain, delays
    nobody else's nulls."""
    b, n = len(seeds), adj.shape[0]
    adjacency = np.empty((0 if census else b, n, n), np.bool_)
    counts = np.zeros((b if census else 0, 16), np.int64)
    proposed = np.zeros(b, np.int64)
    acc_s = np.zeros(b, np.int64)
    acc_m = np.zeros(b, np.int64)
    met = np.zeros(b, np.bool_)
    start, _ = bit_rows(adj)
    taken = np.zeros(1, np.int64)
    for _ in numba.prange(min(workers, b)):
        q = _take(taken)
        while q < b:
            rows = start.copy()
            p, s_acc, m_acc, ok = _chain(rows.reshape(-1), rows.shape[1], singles.copy(), mutual.copy(), reciprocal,
                                         share_single, least, most, accepted_per_edge, seed_state(seeds[q]))
            proposed[q], acc_s[q], acc_m[q], met[q] = p, s_acc, m_acc, ok
            if census:
                census_one(rows, in_rows(rows), table, counts[q])
            else:
                for i in range(n):
                    for j in range(n):
                        adjacency[q, i, j] = _has(rows, i, j) != 0
            q = _take(taken)
    return adjacency, counts, proposed, acc_s, acc_m, met
