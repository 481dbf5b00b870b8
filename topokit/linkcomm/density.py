"""Partition density (Ahn et al. 2010; Eq. 3 of Wang et al. 2024) along the whole dendrogram.

    D = (2 / M) sum_c m_c (m_c - n_c + 1) / ((n_c - 2)(n_c - 1)),   clusters with n_c <= 2 add 0,

with ``m_c`` links and ``n_c`` nodes in cluster ``c`` and ``M`` links in all. In ``directed`` mode
(reciprocal links allowed) the density of a cluster is taken against the directed maximum
``n_c (n_c - 1)``: D = (1 / M) sum_c m_c (m_c - n_c + 1) / (n_c - 1)^2, clusters with n_c <= 1
adding 0. Self-loops count towards ``n_c`` but not towards ``m_c`` or ``M``, so -2/3 <= D <= 1.

:func:`density_after_merges` gives D after every merge of a linkage matrix in O(m log m), without
materialising clusters: a cluster covers a contiguous run of leaves in dendrogram order, and a node
is shared by the two halves of a merge exactly when that merge is the lowest common ancestor of two
of the node's links adjacent in that order (a range-maximum query).
"""

from __future__ import annotations

import numba
import numpy as np

from topokit.linkcomm.links import LinkSet


def cluster_term(m_c, n_c, directed: bool) -> np.ndarray:
    """Each cluster's summand of D before the 1/M or 2/M factor."""
    m_c, n_c = np.asarray(m_c, dtype=np.float64), np.asarray(n_c, dtype=np.float64)
    if directed:
        den = (n_c - 1.0) ** 2
        ok = n_c > 1
    else:
        den = (n_c - 2.0) * (n_c - 1.0)
        ok = n_c > 2
    return np.divide(m_c * (m_c - n_c + 1.0), den, out=np.zeros_like(m_c), where=ok)


def _scale(links: LinkSet, directed: bool) -> float:
    m_real = int((~links.is_loop).sum())
    return (1.0 if directed else 2.0) / max(m_real, 1)


def density_of_labels(links: LinkSet, labels: np.ndarray, directed: bool) -> float:
    """D of the partition of the links given by ``labels`` (computed directly, cluster by cluster)."""
    labels = np.asarray(labels)
    k = int(labels.max()) + 1
    real = ~links.is_loop
    m_c = np.bincount(labels[real], minlength=k)
    pairs = np.unique(np.r_[labels * links.n_nodes + links.sources, labels * links.n_nodes + links.targets])
    n_c = np.bincount(pairs // links.n_nodes, minlength=k)
    return float(_scale(links, directed) * cluster_term(m_c, n_c, directed).sum())


@numba.njit(cache=True)
def _leaf_ranges(left, right, size):
    """First leaf position of every tree node in left-to-right dendrogram order (``size``: leaves
    under every node, the m leaves first), from the root down."""
    m = len(left) + 1
    lo = np.zeros(2 * m - 1, np.int64)
    for t in range(m - 2, -1, -1):
        start = lo[m + t]
        lo[left[t]] = start
        lo[right[t]] = start + size[left[t]]
    return lo


def _range_max(values: np.ndarray, lo: np.ndarray, hi: np.ndarray) -> np.ndarray:
    """max(values[lo..hi]) (inclusive) for many queries, by a sparse table."""
    table = [values]
    span = 1
    while 2 * span <= len(values):
        prev = table[-1]
        table.append(np.maximum(prev[:-span], prev[span:]))
        span *= 2
    length = hi - lo + 1
    level = np.floor(np.log2(length)).astype(np.int64)
    out = np.empty(len(lo), dtype=values.dtype)
    for k in np.unique(level):
        sel = level == k
        t = table[k]
        out[sel] = np.maximum(t[lo[sel]], t[hi[sel] - (1 << int(k)) + 1])
    return out


def density_after_merges(Z: np.ndarray, links: LinkSet, directed: bool) -> np.ndarray:
    """Partition density after each of the ``m - 1`` merges of ``Z`` (rows in order)."""
    m = links.m
    a, b = Z[:, 0].astype(np.int64), Z[:, 1].astype(np.int64)
    sizes = np.r_[np.ones(m, np.int64), Z[:, 3].astype(np.int64)]
    lo = _leaf_ranges(a, b, sizes)
    pos = lo[:m]
    gap_owner = np.empty(m - 1, np.int64)  # gap g sits between leaf positions g and g + 1
    gap_owner[lo[b] - 1] = np.arange(m - 1)
    # nodes shared at each merge: LCAs of a node's links that are adjacent in leaf order
    loop = links.is_loop
    node = np.r_[links.sources, links.targets[~loop]]
    leaf = np.r_[np.arange(m), np.flatnonzero(~loop)]
    order = np.argsort(node * m + pos[leaf])  # by (node, leaf position): distinct keys
    node, p = node[order], pos[leaf[order]]
    same = node[1:] == node[:-1]
    joins = _range_max(gap_owner, p[:-1][same], p[1:][same] - 1)
    shared = np.bincount(joins, minlength=m - 1)
    # prefix sums over leaf order: endpoints and real links per run of leaves; shared nodes per gap
    ends_by_pos = np.empty(m, np.int64)
    ends_by_pos[pos] = np.where(loop, 1, 2)
    real_by_pos = np.empty(m, np.int64)
    real_by_pos[pos] = (~loop).astype(np.int64)
    shared_by_gap = np.zeros(m - 1, np.int64)
    shared_by_gap[lo[b] - 1] = shared
    ends_cum = np.r_[0, np.cumsum(ends_by_pos)]
    real_cum = np.r_[0, np.cumsum(real_by_pos)]
    gap_cum = np.r_[0, np.cumsum(shared_by_gap)]
    start, stop = lo, lo + sizes  # leaf runs [start, stop) of every tree node
    m_node = real_cum[stop] - real_cum[start]
    n_node = ends_cum[stop] - ends_cum[start] - (gap_cum[stop - 1] - gap_cum[start])
    term = cluster_term(m_node, n_node, directed)
    change = term[m:] - term[a] - term[b]
    return _scale(links, directed) * np.cumsum(change)
