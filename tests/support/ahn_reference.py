"""A straightforward heap-based implementation of Ahn, Bagrow & Lehmann's (2010) link clustering.

The oracle of tests/topokit/linkcomm/test_invariance.py and the baseline of bench/linkcomm.py, not
part of the package: dicts of neighbours, a Python loop over every pair of links sharing a node, a
heap of (1 - similarity, pair), union of clusters as Python sets and the partition density updated
cluster by cluster at every level, as in Ahn's reference code. Average linkage is the textbook sparse UPGMA: a heap of cluster-pair summed
similarities with lazy deletion. It reproduces the similarity of each mode of topokit.linkcomm
(undirected, directed facing profiles, linkcomm) from dictionaries, one pair at a time.
"""

from __future__ import annotations

import heapq
from collections import defaultdict
from itertools import combinations


def _vectors(src, dst, weight, diagonal_one):
    """Per node: undirected dict neighbour -> weight, out-dict, in-dict (with the diagonal)."""
    und, out, inn = defaultdict(dict), defaultdict(dict), defaultdict(dict)
    for s, t, w in zip(src, dst, weight):
        und[s][t] = und[t][s] = w
        out[s][t] = w
        inn[t][s] = w
    diag = {}
    for v in und:
        ws = list(out[v].values()) + list(inn[v].values())
        diag[v] = 1.0 if diagonal_one else sum(ws) / len(ws)
    return und, out, inn, diag


def _tanimoto(a, b):
    dot = sum(a[x] * b[x] for x in a.keys() & b.keys())
    return dot / (sum(v * v for v in a.values()) + sum(v * v for v in b.values()) - dot)


def similarities(src, dst, weight, mode="undirected", diagonal_one=False, dirweight=0.5):
    """Heap of (1 - S, link_a, link_b) for every pair of links sharing a node (no self-loops)."""
    und, out, inn, diag = _vectors(src, dst, weight, diagonal_one)
    incident = defaultdict(list)
    for e, (s, t) in enumerate(zip(src, dst)):
        incident[s].append((e, t, "out"))
        incident[t].append((e, s, "in"))
    plain = {v: {**nb, v: diag[v]} for v, nb in und.items()}
    if mode == "directed":
        prof = {v: {**{("o", x): w for x, w in out[v].items()}, **{("i", x): w for x, w in inn[v].items()},
                    ("o", v): diag[v], ("i", v): diag[v]} for v in und}
        flip = {v: {(("i" if k[0] == "o" else "o"), k[1]): w for k, w in p.items()} for v, p in prof.items()}
    heap, seen = [], {}
    for inc in incident.values():
        for (e1, i, r1), (e2, j, r2) in combinations(inc, 2):
            if mode == "undirected":
                s = _tanimoto(plain[i], plain[j])
            elif mode == "directed":
                if r1 == r2:
                    s = _tanimoto(prof[i], prof[j])
                else:  # chain i -> k -> j: i's (out, in) against j's (in, out)
                    s = dirweight * _tanimoto(prof[i], flip[j])
            else:  # linkcomm: entries of common neighbours with mixed orientation scaled by dirweight
                a, b = plain[i], plain[j]
                scale = {c: (1.0 if ((c in out[i]) == (c in out[j])) else dirweight) for c in a.keys() & b.keys()}
                a2 = {x: w * scale.get(x, 1.0) for x, w in a.items()}
                b2 = {x: w * scale.get(x, 1.0) for x, w in b.items()}
                s = _tanimoto(a2, b2)
            key = (e1, e2) if e1 < e2 else (e2, e1)
            if s > seen.get(key, -1.0):
                seen[key] = s
    for (e1, e2), s in seen.items():
        heapq.heappush(heap, (1.0 - s, e1, e2))
    return heap


def _term(m, n):
    return m * (m - n + 1) / ((n - 2) * (n - 1)) if n > 2 else 0.0


def single_linkage(src, dst, heap):
    """Ahn's single linkage: pop pairs by height, merge edge clusters, D at the end of each level."""
    M = len(src)
    cluster_of = list(range(M))
    edges = {c: {c} for c in range(M)}
    nodes = {c: {src[c], dst[c]} for c in range(M)}
    total, curve, last, merged = 0.0, [], None, False
    while heap:
        h, e1, e2 = heapq.heappop(heap)
        if merged and h != last:
            curve.append((last, 2.0 * total / M))
            merged = False
        c1, c2 = cluster_of[e1], cluster_of[e2]
        if c1 == c2:
            continue
        last, merged = h, True
        if len(edges[c1]) < len(edges[c2]):
            c1, c2 = c2, c1
        total -= _term(len(edges[c1]), len(nodes[c1])) + _term(len(edges[c2]), len(nodes[c2]))
        for e in edges[c2]:
            cluster_of[e] = c1
        edges[c1] |= edges.pop(c2)
        nodes[c1] |= nodes.pop(c2)
        total += _term(len(edges[c1]), len(nodes[c1]))
    if merged:
        curve.append((last, 2.0 * total / M))
    return curve


def average_linkage(src, dst, heap):
    """Sparse UPGMA: dict of summed similarities per cluster pair, heap with lazy deletion, D per merge.
    (Pairs of clusters that share no node are never merged: the similarity-0 tail is left out.)"""
    M = len(src)
    sums = defaultdict(dict)
    for h, e1, e2 in heap:
        sums[e1][e2] = sums[e2][e1] = 1.0 - h
    size = {c: 1 for c in range(M)}
    nodes = {c: {src[c], dst[c]} for c in range(M)}
    links = dict(size)
    queue = [(-s, a, b) for a, nb in sums.items() for b, s in nb.items() if a < b]
    heapq.heapify(queue)
    alive, next_id, total, curve = set(range(M)), M, 0.0, []
    while queue:
        neg, a, b = heapq.heappop(queue)
        if a not in alive or b not in alive or abs(sums[a].get(b, 0.0) / (size[a] * size[b]) + neg) > 1e-15:
            continue
        c = next_id
        next_id += 1
        alive -= {a, b}
        total -= _term(links[a], len(nodes[a])) + _term(links[b], len(nodes[b]))
        size[c] = size.pop(a) + size.pop(b)
        links[c] = links.pop(a) + links.pop(b)
        nodes[c] = nodes.pop(a) | nodes.pop(b)
        total += _term(links[c], len(nodes[c]))
        merged = {}
        for x in (a, b):
            for y, s in sums.pop(x).items():
                if y in alive:
                    merged[y] = merged.get(y, 0.0) + s
                    del sums[y][x]
        for y, s in merged.items():
            sums[c][y] = sums[y][c] = s
            heapq.heappush(queue, (-s / (size[c] * size[y]), min(c, y), max(c, y)))
        alive.add(c)
        curve.append((1.0 + neg, 2.0 * total / M))
    return curve


def link_clustering(src, dst, weight, mode="undirected", linkage="single", diagonal_one=False, dirweight=0.5):
    """The whole baseline: similarities, dendrogram and D(h) (single) or merge heights (average)."""
    src, dst, weight = list(map(int, src)), list(map(int, dst)), list(map(float, weight))
    heap = similarities(src, dst, weight, mode, diagonal_one, dirweight)
    if linkage == "single":
        return single_linkage(src, dst, heap)
    return average_linkage(src, dst, heap)
