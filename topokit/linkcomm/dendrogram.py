"""The link dendrogram (Algorithm 1 of Wang et al. 2024): links merged by decreasing similarity.

Both linkages work on the sparse similarity graph of :class:`~topokit.linkcomm.similarity.LinkPairs`
(pairs that share no node have similarity 0) and return a scipy linkage matrix ``Z`` (``m - 1``
rows ``[id_a, id_b, height, n_links]``, height = 1 - similarity, rows sorted by height) that
``scipy.cluster.hierarchy`` can draw and cut. Components of the link graph that share no node are
joined last, at height exactly 1 (similarity 0), so the tree is always complete.

``single``
    Ahn et al.'s single linkage, via the minimum spanning tree of the similarity graph (Gower &
    Ross 1969) computed by scipy; equal heights are merged in (height, first link) order.
``average``
    UPGMA (linkcomm R's default) exact over the full similarity matrix in which absent pairs are
    0: the similarity of clusters A and B is sum S(a, b) / (|A| |B|). Large cluster sets are
    reduced by merging all reciprocal nearest neighbours at once on the sparse cluster graph
    (exact for a reducible linkage such as UPGMA), the last ``DENSE_CLUSTER_LIMIT`` clusters by the
    nearest-neighbour chain on a dense cluster-by-cluster matrix. Ties go to the lowest cluster
    index; floating-point noise that would put a parent below a child is clamped.
"""

from __future__ import annotations

import numpy as np
import scipy.sparse as sp
from scipy.sparse.csgraph import minimum_spanning_tree

from topokit.errors import UnknownNameError
from topokit.linkcomm.similarity import LinkPairs

LINKAGES = ("single", "average")
DENSE_CLUSTER_LIMIT = 4096


def _kruskal_linkage(m: int, us: list, vs: list, hs: list, progress: bool) -> np.ndarray:
    """Linkage rows from merges of items ``us[t]``, ``vs[t]`` at heights ``hs[t]`` (in order), by
    union-find; what is still apart at the end joins at height 1 (similarity 0), lowest item first."""
    parent = list(range(m))
    cluster = list(range(m))
    size = [1] * m
    rows_a, rows_b, rows_h, rows_n = [], [], [], []

    def find(x: int) -> int:
        while parent[x] != x:
            parent[x] = x = parent[parent[x]]
        return x

    def union(x: int, y: int, h: float) -> None:
        if size[x] < size[y]:
            x, y = y, x
        a, b = cluster[x], cluster[y]
        rows_a.append(a if a < b else b)
        rows_b.append(b if a < b else a)
        rows_h.append(h)
        size[x] += size[y]
        rows_n.append(size[x])
        parent[y] = x
        cluster[x] = m + len(rows_h) - 1

    from tqdm.auto import tqdm


    with tqdm(total=m - 1, disable=not progress, desc="single linkage", unit="merge", mininterval=0.5) as bar:
        for x, y, h in zip(us, vs, hs):
            rx, ry = find(x), find(y)
            if rx != ry:
                union(rx, ry, h)
                if progress and not len(rows_h) % 65536:
                    bar.update(65536)
        roots = sorted({find(x) for x in range(m)}, key=cluster.__getitem__)
        for r in roots[1:]:
            union(find(roots[0]), r, 1.0)
        bar.update(m - 1 - bar.n)
    return np.column_stack([rows_a, rows_b, rows_h, rows_n]).astype(np.float64)


def single_linkage(m: int, pairs: LinkPairs, progress: bool = False) -> np.ndarray:
    """Single-linkage tree of ``m`` links from their pair similarities (via the MST)."""
    height = 1.0 - pairs.s
    # scipy's MST drops explicit zeros: a height-0 pair (similarity 1) gets the smallest positive float
    weight = np.where(height > 0, height, np.finfo(np.float64).smallest_subnormal)
    graph = sp.csr_array((weight, (pairs.a, pairs.b)), shape=(m, m))
    tree = sp.coo_array(minimum_spanning_tree(graph))
    h = np.where(tree.data < np.finfo(np.float64).tiny, 0.0, tree.data)
    order = np.lexsort((np.minimum(tree.row, tree.col), h))
    return _kruskal_linkage(m, tree.row[order].tolist(), tree.col[order].tolist(), h[order].tolist(), progress)


def _reciprocal_rounds(m: int, pairs: LinkPairs, limit: int, merges: list, bar):
    """Merge reciprocal nearest neighbours on the sparse cluster graph until <= limit clusters."""
    ids = np.arange(m)
    size = np.ones(m)
    sim = sp.csr_array((pairs.s, (pairs.a, pairs.b)), shape=(m, m))
    sim = (sim + sim.T).tocsr()
    next_id = m
    while len(ids) > limit and sim.nnz:
        k = len(ids)
        sim.sort_indices()
        counts = np.diff(sim.indptr)
        r = np.repeat(np.arange(k), counts)
        c = sim.indices.astype(np.int64)
        avg = sim.data / (size[r] * size[c])
        rows = np.flatnonzero(counts)
        row_max = np.maximum.reduceat(avg, sim.indptr[rows])
        top = np.flatnonzero(avg == np.repeat(row_max, counts[rows]))
        first = top[np.r_[True, r[top][1:] != r[top][:-1]]]  # lowest column among a row's maxima
        best = np.full(k, -1)
        best_val = np.zeros(k)
        best[r[first]], best_val[r[first]] = c[first], avg[first]
        x = np.flatnonzero(best >= 0)
        x = x[(best[best[x]] == x) & (x < best[x])]
        y = best[x]
        slot = np.arange(k)
        slot[y] = x
        new_ids = next_id + np.arange(len(x))
        merges.extend(zip(ids[x].tolist(), ids[y].tolist(), (1.0 - best_val[x]).tolist()))
        next_id += len(x)
        ids = ids.copy()
        ids[x] = new_ids
        keep = np.ones(k, bool)
        keep[y] = False
        coarse = (np.cumsum(keep) - 1)[slot]  # old cluster -> new cluster index
        k_new = int(keep.sum())
        size = np.bincount(coarse, size, k_new)
        cr, cc = coarse[r], coarse[c]
        off = cr != cc
        sim = sp.csr_array((sim.data[off], (cr[off], cc[off])), shape=(k_new, k_new))  # sums duplicates
        ids = ids[keep]
        bar.update(len(x))
    return ids, size, sim, next_id


def _nn_chain(ids, size, sim, next_id: int, merges: list, bar) -> None:
    """Nearest-neighbour chain UPGMA on a dense cluster-by-cluster matrix of summed similarities."""
    total = sim.toarray() if sp.issparse(sim) else np.asarray(sim, dtype=np.float64)
    size = np.asarray(size, dtype=np.float64).copy()
    ids = [int(i) for i in ids]
    k = len(ids)
    active = np.ones(k, bool)
    chain: list[int] = []
    left = k
    while left > 1:
        if not chain:
            chain.append(int(np.flatnonzero(active)[0]))
        x = chain[-1]
        row = total[x] / (size[x] * size)
        row[~active] = -1.0
        row[x] = -1.0
        y = int(np.argmax(row))
        if len(chain) > 1 and row[chain[-2]] >= row[y]:
            y = chain[-2]
        if len(chain) > 1 and y == chain[-2]:
            chain.pop()
            chain.pop()
            merges.append((ids[x], ids[y], 1.0 - float(row[y])))
            total[x] += total[y]
            total[:, x] = total[x]
            total[x, x] = 0.0
            total[y] = 0.0
            total[:, y] = 0.0
            size[x] += size[y]
            active[y] = False
            ids[x] = next_id
            next_id += 1
            left -= 1
            bar.update(1)
        else:
            chain.append(y)


def _sorted_linkage(m: int, merges: list) -> np.ndarray:
    """Merges in creation order (ids: leaves 0..m-1, then m, m+1, ...) -> scipy's sorted Z."""
    a = np.array([r[0] for r in merges], dtype=np.int64)
    b = np.array([r[1] for r in merges], dtype=np.int64)
    h = np.array([r[2] for r in merges], dtype=np.float64)
    count = np.ones(2 * m - 1)
    hh = np.zeros(2 * m - 1)
    for t in range(m - 1):  # sizes, and clamp float noise so a parent is never below a child
        node = m + t
        count[node] = count[a[t]] + count[b[t]]
        hh[node] = max(h[t], hh[a[t]], hh[b[t]])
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
    merges: list = []
    from tqdm.auto import tqdm

    with tqdm(total=m - 1, disable=not progress, desc="average linkage", unit="merge", mininterval=0.5) as bar:
        ids, size, sim, next_id = _reciprocal_rounds(m, pairs, dense_limit, merges, bar)
        if len(ids) > dense_limit:  # nothing similar is left: the rest joins at height 1
            current = int(ids[0])
            for other in ids[1:].tolist():
                merges.append((current, other, 1.0))
                current, next_id = next_id, next_id + 1
                bar.update(1)
        else:
            _nn_chain(ids, size, sim, next_id, merges, bar)
    return _sorted_linkage(m, merges)


def link_dendrogram(m: int, pairs: LinkPairs, linkage: str = "single", progress: bool = False) -> np.ndarray:
    """Scipy linkage matrix of the ``m`` links under ``linkage`` (``single`` or ``average``)."""
    if linkage == "single":
        return single_linkage(m, pairs, progress)
    if linkage == "average":
        return average_linkage(m, pairs, progress)
    raise UnknownNameError("linkage", linkage, LINKAGES)
