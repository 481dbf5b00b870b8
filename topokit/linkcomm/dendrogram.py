"""The link dendrogram (Algorithm 1 of Wang et al. 2024): links merged by decreasing similarity.

Both linkages work on the sparse similarity graph of :class:`~topokit.linkcomm.similarity.LinkPairs`
(pairs that share no node have similarity 0) and return a scipy linkage matrix ``Z`` (``m - 1``
rows ``[id_a, id_b, height, n_links]``, height = 1 - similarity, rows sorted by height) that
``scipy.cluster.hierarchy`` can draw and cut. Components of the link graph that share no node are
joined last, at height exactly 1 (similarity 0), so the tree is always complete.

``single``
    Ahn et al.'s single linkage, via the minimum spanning forest of the similarity graph (Gower &
    Ross 1969), by a compiled filter-Kruskal (the lowest pairs sorted a slice at a time, pairs whose links
    are already joined dropped in between); the forest is unique under the order (height, pair index)
    and its edges are merged in (height, first link) order.
``average``
    UPGMA (linkcomm R's default) exact over the full similarity matrix in which absent pairs are
    0: the similarity of clusters A and B is sum S(a, b) / (|A| |B|). Large cluster sets are
    reduced by merging all reciprocal nearest neighbours at once on the sparse cluster graph
    (exact for a reducible linkage such as UPGMA), the last ``DENSE_CLUSTER_LIMIT`` clusters by the
    nearest-neighbour chain on a dense cluster-by-cluster matrix. Ties go to the lowest cluster
    index; floating-point noise that would put a parent below a child is clamped. Heights are
    sums of similarities, so mathematically equal heights reached by different sums can differ in
    the last bit (1 ulp) and then count as two levels.
"""

from __future__ import annotations

import numba
import numpy as np

from topokit.errors import UnknownNameError
from topokit.linkcomm.similarity import LinkPairs

LINKAGES = ("single", "average")
KRUSKAL_CANDIDATES = 2  # single linkage sorts this many pairs per link at a time (filter-Kruskal)
DENSE_CLUSTER_LIMIT = 1024  # clusters; the dense n x n phase stays in cache (8 MB)


@numba.njit(cache=True)
def _find(parent, x):
    root = x
    while parent[root] != root:
        root = parent[root]
    while parent[x] != root:  # path compression
        parent[x], x = root, parent[x]
    return root


@numba.njit(cache=True)
def _union_rows(m, us, vs, hs):
    """Linkage rows from merges of items ``us[t]``, ``vs[t]`` at heights ``hs[t]`` (in order), by
    union-find; what is still apart at the end joins at height 1 (similarity 0), lowest cluster first."""
    parent = np.arange(m)
    cluster = np.arange(m)
    size = np.ones(m, np.int64)
    rows = np.empty((m - 1, 4))
    t = 0
    for k in range(len(us)):
        x, y = _find(parent, us[k]), _find(parent, vs[k])
        if x != y:
            t = _merge(parent, cluster, size, rows, t, m, x, y, hs[k])
    if t < m - 1:  # components of the link graph: join them at height 1, in order of their cluster ids
        roots = np.empty(m - 1 - t + 1, np.int64)
        r = 0
        for x in range(m):
            if parent[x] == x:
                roots[r] = x
                r += 1
        roots = roots[np.argsort(cluster[roots], kind="mergesort")]
        for k in range(1, len(roots)):
            t = _merge(parent, cluster, size, rows, t, m, _find(parent, roots[0]), roots[k], 1.0)
    return rows


@numba.njit(cache=True, inline="always")
def _merge(parent, cluster, size, rows, t, m, x, y, h):
    if size[x] < size[y]:
        x, y = y, x
    a, b = cluster[x], cluster[y]
    rows[t, 0], rows[t, 1], rows[t, 2] = min(a, b), max(a, b), h
    size[x] += size[y]
    rows[t, 3] = size[x]
    parent[y] = x
    cluster[x] = m + t
    return t + 1


@numba.njit(cache=True)
def _components(m, a, b):
    """Number of connected components of the m links under the pairs (a, b)."""
    parent = np.arange(m)
    count = m
    for k in range(len(a)):
        x, y = _find(parent, a[k]), _find(parent, b[k])
        if x != y:
            parent[max(x, y)] = min(x, y)
            count -= 1
    return count


@numba.njit(cache=True)
def _kruskal(parent, a, b, order, tree, t):
    """Kruskal's scan of the pairs ``order`` (ascending height, ties by index), growing the forest
    ``parent`` whose first ``t`` edges are in ``tree``; stops when ``tree`` is full. Returns the new t."""
    for k in order:
        if t == len(tree):
            break
        x, y = _find(parent, a[k]), _find(parent, b[k])
        if x != y:
            parent[max(x, y)] = min(x, y)
            tree[t] = k
            t += 1
    return t


@numba.njit(cache=True)
def _split(parent, a, b, height, rest, cut):
    """The pairs of ``rest`` whose links are still in different trees of ``parent``, split into
    those with height <= ``cut`` and the others (both in order); the joined ones are dropped."""
    apart = np.empty(len(rest), np.bool_)
    n_low = n_high = 0
    for p in range(len(rest)):
        apart[p] = _find(parent, a[rest[p]]) != _find(parent, b[rest[p]])
        if apart[p]:
            if height[rest[p]] <= cut:
                n_low += 1
            else:
                n_high += 1
    low, high = np.empty(n_low, rest.dtype), np.empty(n_high, rest.dtype)
    n_low = n_high = 0
    for p in range(len(rest)):
        if apart[p]:
            if height[rest[p]] <= cut:
                low[n_low] = rest[p]
                n_low += 1
            else:
                high[n_high] = rest[p]
                n_high += 1
    return low, high


def _cut_for(height: np.ndarray, rest: np.ndarray, k: int) -> float:
    """A height below which about ``k`` of the pairs ``rest`` lie (from an evenly strided sample of
    them; any value is correct, the sample only sizes the round); infinite when k covers them all."""
    if k >= len(rest):
        return np.inf
    sample = height[rest[::max(1, len(rest) // 65536)]]
    return float(np.partition(sample, k * len(sample) // len(rest))[k * len(sample) // len(rest)])


@numba.njit(cache=True)
def _ties_by_index(order, height):
    """``order`` (pair ids sorted by height) with every run of equal heights put in ascending id
    order, in place: the order (height, pair id) at the cost of an unstable sort."""
    start = 0
    for k in range(1, len(order) + 1):
        if k == len(order) or height[order[k]] != height[order[start]]:
            if k - start > 1:
                order[start:k] = np.sort(order[start:k])
            start = k
    return order


def _by_height(pairs: np.ndarray, height: np.ndarray) -> np.ndarray:
    """``pairs`` (pair ids) sorted by (height, pair id)."""
    return _ties_by_index(pairs[np.argsort(height[pairs])], height)


def _spanning_forest(m: int, a, b, height) -> np.ndarray:
    """Positions of the minimum spanning forest's pairs, unique under the order (height, pair index).

    Filter-Kruskal: about ``KRUSKAL_CANDIDATES * m`` of the lowest pairs left (every pair up to a
    height) are sorted and scanned, the pairs above them whose links are already joined are
    dropped, and so on until the forest spans as many links as all pairs do."""
    want = m - _components(m, a, b)
    parent, tree, t = np.arange(m), np.empty(want, np.int64), 0
    rest = np.arange(len(height), dtype=np.int32 if len(height) < 2**31 else np.int64)
    while t < want:
        chosen, rest = _split(parent, a, b, height, rest, _cut_for(height, rest, KRUSKAL_CANDIDATES * m))
        t = _kruskal(parent, a, b, _by_height(chosen, height), tree, t)
    return tree


def single_linkage(m: int, pairs: LinkPairs, progress: bool = False) -> np.ndarray:
    """Single-linkage tree of ``m`` links from their pair similarities (via the minimum spanning forest).

    The forest (:func:`_spanning_forest`) is the unique one under the order (height, pair index);
    its edges are merged in (height, first link) order."""
    height = 1.0 - pairs.s
    a, b = pairs.a, pairs.b
    tree = _spanning_forest(m, a, b, height)
    u, v, h = a[tree], b[tree], height[tree]
    first = np.lexsort((np.minimum(u, v), h))
    from tqdm.auto import tqdm

    with tqdm(total=m - 1, disable=not progress, desc="single linkage", unit="merge") as bar:
        rows = _union_rows(m, u[first], v[first], h[first])
        bar.update(m - 1)
    return rows


@numba.njit(cache=True)
def _round(k, r, c, w, size, ids, next_id, ma, mb, mh, t, nr, nc, nw):  # noqa: C901  one compiled pass per step
    """One round on the cluster graph (pairs r < c with summed similarity w, k clusters): merge every
    pair of reciprocal nearest neighbours (average similarity, ties to the lowest index). Appends the
    merges to (ma, mb, mh) from row t and writes the contracted graph's pairs to the first entries of
    the buffers (nr, nc, nw); returns its cluster count, pair count, sizes, ids, next id and t."""
    best = np.full(k, -1, np.int64)
    best_val = np.full(k, -1.0)
    for e in range(len(r)):
        x, y = r[e], c[e]
        val = w[e] / (size[x] * size[y])
        if val > best_val[x] or (val == best_val[x] and y < best[x]):
            best_val[x], best[x] = val, y
        if val > best_val[y] or (val == best_val[y] and x < best[y]):
            best_val[y], best[y] = val, x
    coarse = np.empty(k, np.int64)
    keep = 0
    for x in range(k):
        y = best[x]
        if y >= 0 and x > y and best[y] == x:  # x merges into y < x
            continue
        coarse[x] = keep
        keep += 1
    new_size = np.zeros(keep)
    new_ids = np.empty(keep, np.int64)
    for x in range(k):
        y = best[x]
        if y >= 0 and x > y and best[y] == x:
            coarse[x] = coarse[y]
            continue
        new_ids[coarse[x]] = ids[x]
    for x in range(k):
        y = best[x]
        if y >= 0 and x < y and best[y] == x:
            ma[t], mb[t], mh[t] = ids[x], ids[y], 1.0 - best_val[x]
            new_ids[coarse[x]] = next_id
            next_id += 1
            t += 1
        new_size[coarse[x]] += size[x]
    # contract: bucket the surviving pairs by their new first cluster, then sum duplicates in place
    count = np.zeros(keep + 1, np.int64)
    for e in range(len(r)):
        x, y = coarse[r[e]], coarse[c[e]]
        if x != y:
            count[min(x, y) + 1] += 1
    start = np.cumsum(count)
    fill = start[:-1].copy()
    for e in range(len(r)):
        x, y = coarse[r[e]], coarse[c[e]]
        if x != y:
            lo, hi = min(x, y), max(x, y)
            f = fill[lo]
            nr[f], nc[f], nw[f] = lo, hi, w[e]
            fill[lo] = f + 1
    mark = np.full(keep, -1, np.int64)
    pos = np.empty(keep, np.int64)
    out = 0
    for row in range(keep):
        for e in range(start[row], start[row + 1]):
            col = nc[e]
            if mark[col] != row:
                mark[col], pos[col] = row, out
                nr[out], nc[out], nw[out] = row, col, nw[e]
                out += 1
            else:
                nw[pos[col]] += nw[e]
    return keep, out, new_size, new_ids, next_id, t


def _reciprocal_rounds(m: int, pairs: LinkPairs, limit: int, merges, bar):
    """Merge reciprocal nearest neighbours on the sparse cluster graph until <= limit clusters (the
    rounds write their cluster graphs to two buffers in turn: fresh pages of a large graph cost more
    than the round's work)."""
    ma, mb, mh = merges
    k, r, c, w = m, pairs.a, pairs.b, pairs.s
    size, ids, next_id, t = np.ones(m), np.arange(m, dtype=np.int64), m, 0
    buffers = [(np.empty(len(r), np.int32), np.empty(len(r), np.int32), np.empty(len(r))) for _ in range(2)]
    turn = 0
    while k > limit and len(r):
        before = t
        nr, nc, nw = buffers[turn]
        k, n, size, ids, next_id, t = _round(k, r, c, w, size, ids, next_id, ma, mb, mh, t, nr, nc, nw)
        r, c, w, turn = nr[:n], nc[:n], nw[:n], 1 - turn
        bar.update(t - before)
    return k, r, c, w, size, ids, next_id, t


@numba.njit(cache=True)
def _nearest(total, size, active, x):
    """The active cluster of highest average similarity to ``x`` (ties to the lowest index), and it."""
    y, best = -1, -np.inf
    for j in range(len(size)):
        val = total[x, j] / (size[x] * size[j]) if active[j] and j != x else -1.0
        if val > best:
            y, best = j, val
    return y, best


@numba.njit(cache=True)
def _nn_chain(k, r, c, w, size, ids, next_id, ma, mb, mh, t):
    """Nearest-neighbour chain UPGMA on a dense cluster-by-cluster matrix of summed similarities.

    Nearest neighbours as in :func:`_round` (ties to the lowest index; a merged cluster takes the
    lower index of its two), and only reciprocal pairs merge, so both phases break ties alike: a
    chain whose top points back to a predecessor that now prefers another cluster (an equal
    similarity to a cluster merged since, at a lower index) drops its top instead."""
    total = np.zeros((k, k))
    for e in range(len(r)):
        total[r[e], c[e]] += w[e]
        total[c[e], r[e]] += w[e]
    size = size.copy()
    ids = ids.copy()
    active = np.ones(k, np.bool_)
    chain = np.empty(k, np.int64)
    depth = 0
    left = k
    first = 0
    while left > 1:
        if depth == 0:
            while not active[first]:
                first += 1
            chain[0] = first
            depth = 1
        x = chain[depth - 1]
        y, best = _nearest(total, size, active, x)
        if depth == 1 or y != chain[depth - 2]:
            chain[depth] = y
            depth += 1
        elif _nearest(total, size, active, y)[0] != x:
            depth -= 1
        else:
            depth -= 2
            ma[t], mb[t], mh[t] = ids[x], ids[y], 1.0 - best
            t += 1
            lo, hi = min(x, y), max(x, y)
            for j in range(k):
                total[lo, j] += total[hi, j]
            for j in range(k):
                total[j, lo] = total[lo, j]
            total[lo, lo] = 0.0
            for j in range(k):
                total[hi, j] = 0.0
                total[j, hi] = 0.0
            size[lo] += size[hi]
            active[hi] = False
            ids[lo] = next_id
            next_id += 1
            left -= 1
    return t


@numba.njit(cache=True)
def _sizes_and_heights(m, a, b, h):
    """Sizes of the tree nodes, and heights clamped so that a parent is never below a child."""
    count = np.ones(2 * m - 1)
    hh = np.zeros(2 * m - 1)
    for t in range(m - 1):
        node = m + t
        count[node] = count[a[t]] + count[b[t]]
        hh[node] = max(h[t], max(hh[a[t]], hh[b[t]]))
    return count, hh


def _sorted_linkage(m: int, merges) -> np.ndarray:
    """Merges in creation order (ids: leaves 0..m-1, then m, m+1, ...) -> scipy's sorted Z."""
    a, b, h = merges
    count, hh = _sizes_and_heights(m, a, b, h)
    h = hh[m:]
    order = np.argsort(h, kind="stable")
    rank = np.empty(m - 1, np.int64)
    rank[order] = np.arange(m - 1)
    new_id = np.r_[np.arange(m), m + rank]
    za, zb = new_id[a[order]], new_id[b[order]]
    return np.column_stack([np.minimum(za, zb), np.maximum(za, zb), h[order], count[m + order]])


def average_linkage(m: int, pairs: LinkPairs, progress: bool = False, dense_limit: int | None = None) -> np.ndarray:
    """Exact UPGMA tree of ``m`` links, absent pairs counting as similarity 0."""
    dense_limit = DENSE_CLUSTER_LIMIT if dense_limit is None else dense_limit
    merges = (np.empty(m - 1, np.int64), np.empty(m - 1, np.int64), np.empty(m - 1))
    from tqdm.auto import tqdm

    with tqdm(total=m - 1, disable=not progress, desc="average linkage", unit="merge", mininterval=0.5) as bar:
        k, r, c, w, size, ids, next_id, t = _reciprocal_rounds(m, pairs, dense_limit, merges, bar)
        if k > dense_limit:  # nothing similar is left: the rest joins at height 1
            current = int(ids[0])
            for other in ids[1:].tolist():
                merges[0][t], merges[1][t], merges[2][t] = current, other, 1.0
                current, next_id, t = next_id, next_id + 1, t + 1
        else:
            t = _nn_chain(k, r, c, w, size, ids, next_id, *merges, t)
        bar.update(m - 1 - bar.n)
    return _sorted_linkage(m, merges)


def link_dendrogram(m: int, pairs: LinkPairs, linkage: str = "single", progress: bool = False) -> np.ndarray:
    """Scipy linkage matrix of the ``m`` links under ``linkage`` (``single`` or ``average``)."""
    if linkage == "single":
        return single_linkage(m, pairs, progress)
    if linkage == "average":
        return average_linkage(m, pairs, progress)
    raise UnknownNameError("linkage", linkage, LINKAGES)
