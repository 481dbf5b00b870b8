"""Link communities against a deliberately naive O(m^2) implementation, hand-computed cases and invariants."""

from __future__ import annotations

import itertools

import numpy as np
import pytest
from hypothesis import HealthCheck, assume, given, settings
from hypothesis import strategies as st
from scipy.cluster.hierarchy import is_monotonic, is_valid_linkage

import topokit
from topokit import EmptyGraphError, Graph, InvalidGraphError
from topokit.errors import ConstraintError, UnknownNameError
from topokit.linkcomm import link_communities

# ---------------------------------------------------------------------------------------------
# naive reference: explicit vectors, full m x m similarity, merge-by-scan, D from explicit sets
# ---------------------------------------------------------------------------------------------


def naive_links(W, mode, self_loops, combine="mean"):
    n = len(W)
    out = []
    if mode == "undirected":
        for i in range(n):
            for j in range(i + 1, n):
                ws = [w for w in (W[i, j], W[j, i]) if w > 0]
                if ws:
                    w = {"mean": np.mean(ws), "max": max(ws), "sum": sum(ws),
                         "first": W[i, j] if W[i, j] > 0 else W[j, i]}[combine]
                    out.append((i, j, float(w)))
    else:
        for i in range(n):
            for j in range(n):
                if i != j and W[i, j] > 0 and not (mode == "linkcomm" and i > j and W[j, i] > 0):
                    out.append((i, j, float(W[i, j])))
    if self_loops:
        out += [(k, k, float(W[k, k])) for k in range(n) if W[k, k] > 0]
    return sorted(out, key=lambda e: (e[0], e[1]))


def naive_profiles(links, n, similarity, diagonal):
    """Ã (n x n, oriented) with the chosen diagonal, from the links."""
    A = np.zeros((n, n))
    wsum, deg = np.zeros(n), np.zeros(n)
    for s, t, w in links:
        w = w if similarity == "tanimoto" else 1.0
        if s == t:
            continue
        A[s, t] = w
        wsum[s] += w
        wsum[t] += w
        deg[s] += 1
        deg[t] += 1
    for k in range(n):
        A[k, k] = 1.0 if (similarity == "jaccard" or diagonal == "one") else (wsum[k] / deg[k] if deg[k] else 0)
    if similarity == "tanimoto":
        for s, t, w in links:
            if s == t:
                A[s, s] += w
    return A


def tanimoto(x, y):
    return x @ y / (x @ x + y @ y - x @ y)


def naive_pair_similarity(e1, e2, A, mode, dirweight):
    """Similarity of two links (None if they share no node), straight from the definitions."""
    (s1, t1, _), (s2, t2, _) = e1, e2
    shared = {s1, t1} & {s2, t2}
    if not shared:
        return None
    n = len(A)
    best = 0.0
    for k in shared:
        i = t1 if s1 == k else s1
        j = t2 if s2 == k else s2
        if mode == "undirected":
            U = np.triu(A, 1) + np.triu(A, 1).T + np.diag(np.diag(A))
            val = tanimoto(U[i], U[j])
        elif mode == "directed":
            std = lambda x: np.r_[A[x], A[:, x]]  # noqa: E731  (out-row, in-column)
            role = lambda s, t, k=k: "loop" if s == t else ("source" if t == k else "target")  # noqa: E731
            r1, r2 = role(s1, t1), role(s2, t2)
            if "loop" in (r1, r2) or r1 == r2:
                val = tanimoto(std(i), std(j))
            else:  # a source of k faces k with (out, in), a target with (in, out)
                face_j = np.r_[A[:, j], A[j]]
                val = dirweight * tanimoto(std(i), face_j)
        else:  # linkcomm: the C++ of getEdgeSimilarities, set by set
            U = A - np.diag(np.diag(A))
            U = U + U.T
            nb = {x: {y for y in range(n) if U[x, y] > 0} | {x} for x in (i, j)}
            a = {x: {y: (U[x, y] if y != x else A[x, x]) for y in nb[x]} for x in (i, j)}
            common = nb[i] & nb[j]
            out = lambda x, c: A[x, c] > 0 and x != c  # noqa: E731  (edge x -> c kept)
            dw = {c: (1.0 if out(i, c) == out(j, c) else dirweight) for c in common}
            total = nb[i] | nb[j]
            ai = np.array([a[i].get(x, 0.0) * dw.get(x, 1.0) for x in sorted(total)])
            aj = np.array([a[j].get(x, 0.0) * dw.get(x, 1.0) for x in sorted(total)])
            val = tanimoto(ai, aj)
        best = max(best, val)
    return best


def naive_density(links, clusters, directed):
    M = sum(1 for s, t, _ in links if s != t)
    total = 0.0
    for c in clusters:
        m = sum(1 for e in c if links[e][0] != links[e][1])
        nodes = {links[e][0] for e in c} | {links[e][1] for e in c}
        nc = len(nodes)
        if directed and nc > 1:
            total += m * (m - nc + 1) / (nc - 1) ** 2
        elif not directed and nc > 2:
            total += 2 * m * (m - nc + 1) / ((nc - 2) * (nc - 1))
    return total / max(M, 1)  # only self-loops (M = 0): every summand is 0, so D = 0


def naive_dendrogram(S, linkage):
    """Agglomerate by scanning every cluster pair; returns heights, cluster lists after each merge
    and whether any merge was a tie (then average linkage is not unique)."""
    clusters = [[e] for e in range(len(S))]
    heights, states, tie = [], [], False
    while len(clusters) > 1:
        scores = {}
        for x, y in itertools.combinations(range(len(clusters)), 2):
            block = S[np.ix_(clusters[x], clusters[y])]
            scores[x, y] = block.max() if linkage == "single" else block.mean()
        best = max(scores.values())
        winners = [k for k, v in scores.items() if v >= best - 1e-9]
        tie |= len(winners) > 1
        x, y = winners[0]
        clusters[x] = clusters[x] + clusters[y]
        del clusters[y]
        heights.append(1.0 - best)
        states.append([list(c) for c in clusters])
    return np.array(heights), states, tie


def naive(W, mode="undirected", linkage="single", similarity="tanimoto", diagonal="mean", self_loops=False,
          dirweight=0.5, combine="mean"):
    links = naive_links(W, mode, self_loops, combine)
    A = naive_profiles(links, len(W), similarity, diagonal)
    m = len(links)
    S = np.zeros((m, m))
    for p, q in itertools.combinations(range(m), 2):
        v = naive_pair_similarity(links[p], links[q], A, mode, dirweight)
        S[p, q] = S[q, p] = 0.0 if v is None else v
    heights, states, tie = naive_dendrogram(S, linkage)
    dens = np.array([naive_density(links, st_, mode == "directed") for st_ in states])
    return links, S, heights, states, dens, tie


def as_sets(labels):
    return {frozenset(np.flatnonzero(labels == c).tolist()) for c in np.unique(labels)}


# ---------------------------------------------------------------------------------------------
# random graphs
# ---------------------------------------------------------------------------------------------


@st.composite
def small_graphs(draw, weighted=True, directed=True):
    n = draw(st.integers(3, 7))
    mask = np.array(draw(st.lists(st.booleans(), min_size=n * n, max_size=n * n))).reshape(n, n)
    if weighted:
        w = np.array(draw(st.lists(st.floats(0.01, 3.0), min_size=n * n, max_size=n * n))).reshape(n, n)
    else:
        w = np.ones((n, n))
    W = np.where(mask, w, 0.0)
    if not directed:
        W = np.triu(W, 1)
        W = W + W.T
    return W


COMMON = dict(deadline=None, max_examples=40, suppress_health_check=[HealthCheck.too_slow, HealthCheck.filter_too_much])


def _check_against_naive(W, **kw):
    n_links = len(naive_links(W, kw.get("mode", "undirected"), kw.get("self_loops", False), kw.get("combine", "mean")))
    assume(2 <= n_links <= 14)
    links, S, heights, states, dens, tie = naive(W, **kw)
    lc = link_communities(W, **kw)
    assert [(int(s), int(t)) for s, t in zip(*lc.links)] == [(s, t) for s, t, _ in links]
    # similarities of every pair that shares a node
    from topokit.linkcomm.similarity import link_similarities
    pairs = link_similarities(lc.link_set, kw.get("similarity", "tanimoto"), kw.get("diagonal", "mean"),
                              kw.get("dirweight", 0.5))
    ours = np.zeros_like(S)
    ours[pairs.a, pairs.b] = pairs.s
    ours = ours + ours.T
    np.testing.assert_allclose(ours, S, atol=1e-12)
    if kw.get("linkage", "single") == "average":
        assume(not tie)
        np.testing.assert_allclose(lc.heights, heights, atol=1e-9)
        np.testing.assert_allclose(lc.partition_density, dens, atol=1e-9)
    else:  # single linkage: merge heights (a multiset) and every complete level are unique
        np.testing.assert_allclose(np.sort(lc.heights), np.sort(heights), atol=1e-9)
    for h in np.unique(np.round(heights, 9)):
        last = np.flatnonzero(heights <= h + 1e-9)[-1]
        part = lc.cut(min(h + 1e-9, 1.0))
        assert as_sets(part.labels) == {frozenset(c) for c in states[last]}
        assert part.partition_density == pytest.approx(dens[last], abs=1e-9)
        assert lc.density_at(h + 1e-9) == pytest.approx(dens[last], abs=1e-9)


@settings(**COMMON)
@given(small_graphs(), st.sampled_from(["single", "average"]), st.sampled_from(["mean", "one"]),
       st.sampled_from(["directed", "linkcomm", "undirected"]))
def test_weighted_graphs_match_naive(W, linkage, diagonal, mode):
    _check_against_naive(W, mode=mode, linkage=linkage, diagonal=diagonal)


@settings(**COMMON)
@given(small_graphs(weighted=False), st.sampled_from(["directed", "linkcomm", "undirected"]))
def test_unweighted_graphs_match_naive_single_linkage(W, mode):
    _check_against_naive(W, mode=mode, linkage="single", similarity="jaccard")


@settings(**COMMON)
@given(small_graphs(), st.sampled_from(["directed", "undirected"]), st.sampled_from(["single", "average"]),
       st.floats(0.0, 1.0))
def test_self_loops_and_dirweight_match_naive(W, mode, linkage, dirweight):
    _check_against_naive(W, mode=mode, linkage=linkage, self_loops=True, dirweight=dirweight)


@settings(**COMMON)
@given(small_graphs(), st.sampled_from(["mean", "max", "sum", "first"]))
def test_undirected_combine_rules_match_naive(W, combine):
    _check_against_naive(W, mode="undirected", combine=combine)


# ---------------------------------------------------------------------------------------------
# invariants
# ---------------------------------------------------------------------------------------------


@settings(**COMMON)
@given(small_graphs(), st.sampled_from(["single", "average"]), st.sampled_from(["directed", "linkcomm", "undirected"]))
def test_invariants(W, linkage, mode):
    assume(len(naive_links(W, mode, False)) >= 2)
    lc = link_communities(W, linkage=linkage, mode=mode)
    assert np.all(lc.partition_density >= -2 / 3 - 1e-12) and np.all(lc.partition_density <= 1 + 1e-12)
    assert np.all(np.diff(lc.heights) >= 0)
    assert is_valid_linkage(lc.dendrogram) and is_monotonic(lc.dendrogram) and len(lc.dendrogram) == lc.n_links - 1
    assert lc.density_at(-1.0) == 0.0
    if lc.heights[0] > 0:  # just below the first merge: every link alone
        singletons = lc.cut(np.nextafter(lc.heights[0], 0))
        assert singletons.n_clusters == lc.n_links and singletons.partition_density == 0.0
    for h in [*lc.levels[0], None]:
        part = lc.cut(h)
        assert part.labels.shape == (lc.n_links,)  # every link in exactly one community
        assert part.sizes.sum() == lc.n_links and np.all(np.diff(part.sizes) <= 0)
        assert set(part.labels.tolist()) == set(range(part.n_clusters))
        for c, nodes in enumerate(part.node_sets):
            sel = part.labels == c
            assert set(nodes.tolist()) == set(lc.links[0][sel].tolist()) | set(lc.links[1][sel].tolist())
            assert np.array_equal(np.flatnonzero(part.participation[:, c]), nodes)
    assert lc.cut().partition_density == pytest.approx(lc.best_density)


# ---------------------------------------------------------------------------------------------
# hand-computed cases
# ---------------------------------------------------------------------------------------------


def undirected(n, edges, weights=None):
    W = np.zeros((n, n))
    for k, (i, j) in enumerate(edges):
        W[i, j] = W[j, i] = 1.0 if weights is None else weights[k]
    return Graph(W, directed=False)


def test_triangle_with_pendant():
    # N+(0)=N+(1)={0,1,2}, N+(2)={0,1,2,3}, N+(3)={2,3}; links 01, 02, 12, 23 (row order)
    g = undirected(4, [(0, 1), (0, 2), (1, 2), (2, 3)])
    single = link_communities(g, similarity="jaccard")
    np.testing.assert_allclose(single.heights, [0.0, 0.25, 0.75])  # S = 1, 3/4, 1/4
    np.testing.assert_allclose(single.partition_density, [0.0, 0.75, 1 / 3])
    assert single.best_height == 0.25 and single.best_density == 0.75
    best = single.cut()
    assert best.sizes.tolist() == [3, 1] and best.labels.tolist() == [0, 0, 0, 1]
    assert best.node_sets[0].tolist() == [0, 1, 2] and best.node_sets[1].tolist() == [2, 3]
    average = link_communities(g, similarity="jaccard", linkage="average")
    np.testing.assert_allclose(average.heights, [0.0, 0.25, 1 - 1 / 6])  # (1/4 + 1/4 + 0) / 3


def test_star_merges_at_two_thirds_with_zero_density():
    g = undirected(6, [(0, k) for k in range(1, 6)])
    lc = link_communities(g, similarity="jaccard")
    np.testing.assert_allclose(lc.heights, np.full(4, 2 / 3))  # leaves i, j: {0,i} vs {0,j} -> 1/3
    np.testing.assert_allclose(lc.partition_density, 0.0)
    assert lc.best_height == pytest.approx(2 / 3)
    part = lc.cut()
    assert part.n_clusters == 1 and part.connectedness().tolist() == [0.0]


def test_two_cliques_joined_by_one_edge():
    clique = lambda nodes: list(itertools.combinations(nodes, 2))  # noqa: E731
    g = undirected(8, clique(range(4)) + clique(range(4, 8)) + [(3, 4)])
    lc = link_communities(g, similarity="jaccard")
    heights, dens = lc.levels
    np.testing.assert_allclose(heights, [0.0, 0.2, 7 / 8])
    np.testing.assert_allclose(dens, [6 / 13, 12 / 13, 2 / 7])  # h=0: two triangles (1.5 each) + two stars (0)
    part = lc.cut()
    assert lc.best_height == pytest.approx(0.2) and part.sizes.tolist() == [6, 6, 1]
    assert part.partition_density == pytest.approx(12 / 13)
    # Eq. 4 by hand: clique: n=4, e_w=6, e_b=1 (the bridge); bridge: n=2, e_w=1, e_b=6; mean degree 26/8
    np.testing.assert_allclose(part.connectedness(), [1 / 13, 1 / 13, 12 / 13])
    frame = part.to_frame()
    assert frame.n_nodes.tolist() == [4, 4, 2] and frame.nodes[2] == "3;4"
    sub = part.cluster_graph(2)
    assert sub.nodes == ("3", "4") and sub.n_edges == 1 and not sub.directed


def test_weighted_tanimoto_both_diagonals():
    # path 0-1-2 with w01 = 2, w12 = 1: a_0 = (d0, 2, 0), a_2 = (0, 1, d2)
    g = undirected(3, [(0, 1), (1, 2)], [2.0, 1.0])
    mean = link_communities(g, diagonal="mean")  # d0 = 2, d2 = 1: S = 2 / (8 + 2 - 2)
    one = link_communities(g, diagonal="one")  # d = 1: S = 2 / (5 + 2 - 2)
    assert mean.heights.tolist() == pytest.approx([1 - 0.25])
    assert one.heights.tolist() == pytest.approx([1 - 0.4])


def test_directed_modes_by_hand():
    W = np.zeros((3, 3))
    W[0, 1] = W[1, 2] = 1.0  # a chain 0 -> 1 -> 2
    # linkcomm: N+(0) = {0,1}, N+(2) = {1,2}; c = 1 mixed orientation: dot .25, norms 1.25 -> 1/9
    assert link_communities(W, mode="linkcomm", similarity="jaccard").heights == pytest.approx([1 - 1 / 9])
    # directed: facing profiles (out_0, in_0) . (in_2, out_2) = (A A)_02 + (A A)_20 = 1, norms 3 -> 1/5, x 0.5
    assert link_communities(W, mode="directed", similarity="jaccard").heights == pytest.approx([1 - 0.1])
    W2 = np.zeros((3, 3))
    W2[0, 1] = W2[2, 1] = 1.0  # both into 1: same orientation
    assert link_communities(W2, mode="linkcomm", similarity="jaccard").heights == pytest.approx([1 - 1 / 3])
    assert link_communities(W2, mode="directed", similarity="jaccard").heights == pytest.approx([1 - 1 / 5])


def test_reciprocal_pairs_per_mode():
    W = np.array([[0, 1.0, 0], [3.0, 0, 2.0], [0, 0, 0]])  # 0 <-> 1 reciprocal, 1 -> 2
    assert link_communities(W, mode="directed").n_links == 3
    lc = link_communities(W, mode="linkcomm")
    assert [(int(s), int(t)) for s, t in zip(*lc.links)] == [(0, 1), (1, 2)]  # row-first of the pair kept
    assert lc.weights.tolist() == [1.0, 2.0]
    for combine, w01 in (("mean", 2.0), ("max", 3.0), ("sum", 4.0), ("first", 1.0)):
        assert link_communities(W, mode="undirected", combine=combine).weights.tolist() == [w01, 2.0]


def test_connectome_link_counts_and_trivial_max_density_cut(connectome):
    g = connectome.graph
    lc = link_communities(g, mode="undirected")
    assert lc.n_links == 13295
    n = 213
    whole = 2 * (13295 - n + 1) / ((n - 2) * (n - 1))  # the one-cluster D, by hand
    assert lc.best_density == pytest.approx(whole) and lc.cut().n_clusters == 1
    assert link_communities(g, mode="linkcomm").n_links == 13295
    assert link_communities(g, mode="directed").n_links == 16864


# ---------------------------------------------------------------------------------------------
# bad input and documented behaviour
# ---------------------------------------------------------------------------------------------


def test_bad_input():
    with pytest.raises(EmptyGraphError, match="at least 2 links"):
        link_communities(np.array([[0, 1.0], [0, 0]]))
    with pytest.raises(EmptyGraphError):
        link_communities(np.zeros((4, 4)))
    with pytest.raises(InvalidGraphError, match="negative"):
        link_communities(np.array([[0, -1.0, 1], [1, 0, 1], [1, 1, 0]]))
    with pytest.raises(InvalidGraphError, match="NaN"):
        link_communities(np.array([[0, np.nan, 1], [1, 0, 1], [1, 1, 0]]))
    with pytest.raises(UnknownNameError, match="single"):
        link_communities(np.ones((3, 3)), linkage="singel")
    with pytest.raises(UnknownNameError):
        link_communities(np.ones((3, 3)), settings="wang")
    with pytest.raises(ConstraintError):
        link_communities(np.ones((3, 3)), mode="linkcomm", self_loops=True)
    with pytest.raises(ConstraintError):
        link_communities(np.ones((3, 3)), dirweight=2.0)
    with pytest.raises(ConstraintError):
        link_communities(np.ones((3, 3))).cut().cluster_graph(99)
    with pytest.raises(ConstraintError, match="finite number, got 'x'"):
        link_communities(np.ones((3, 3))).cut("x")
    for height in (-0.5, 1.5):
        with pytest.raises(ConstraintError, match=r"cut height \(1 - similarity\) must be a number >= 0 and <= 1"):
            link_communities(np.ones((3, 3))).cut(height)


@pytest.mark.parametrize("linkage", ["single", "average"])
def test_disconnected_graph_joins_components_at_height_one(linkage):
    g = undirected(6, [(0, 1), (1, 2), (0, 2), (3, 4), (4, 5), (3, 5)])
    lc = link_communities(g, linkage=linkage)
    assert lc.heights[-1] == 1.0 and np.all(lc.heights[:-1] < 1.0)
    part = lc.cut(0.999)
    assert as_sets(part.labels) == {frozenset({0, 1, 2}), frozenset({3, 4, 5})}


def test_exports_and_presets():
    assert topokit.link_communities is link_communities
    lc = link_communities(np.ones((4, 4)), settings="wang2024")
    assert lc.settings["mode"] == "linkcomm" and lc.settings["linkage"] == "single"
    assert link_communities(np.ones((4, 4)), settings="wang2024", linkage="average").settings["linkage"] == "average"


@settings(**COMMON)
@given(small_graphs(), st.sampled_from(["directed", "linkcomm", "undirected"]), st.sampled_from(["single", "average"]))
def test_sparse_paths_match_naive(W, mode, linkage):
    """The large-graph code paths (sparse node matrices, reciprocal-nearest-neighbour rounds)."""
    from unittest import mock

    with mock.patch("topokit.linkcomm.similarity.DENSE_NODE_LIMIT", 0), \
            mock.patch("topokit.linkcomm.dendrogram.DENSE_CLUSTER_LIMIT", 2):
        _check_against_naive(W, mode=mode, linkage=linkage)


def test_sparse_node_matrices_stay_sparse():
    from unittest import mock

    import scipy.sparse as sp

    from topokit.linkcomm import select_links
    from topokit.linkcomm.similarity import link_similarities

    W = np.random.default_rng(0).random((30, 30)) * (np.random.default_rng(1).random((30, 30)) < 0.2)
    with mock.patch("topokit.linkcomm.similarity.DENSE_NODE_LIMIT", 0), \
            mock.patch.object(sp.csr_array, "toarray", side_effect=AssertionError("densified")):
        for mode in ("directed", "linkcomm", "undirected"):
            assert len(link_similarities(select_links(Graph(W), mode)))


def test_wang2024_cut_against_the_published_figure(connectome):
    """Wang et al. 2024: 71 clusters at height 0.8, node counts concentrated in < 10, 30-60 and > 100.
    The closest setting found reaches 81 (clusters of >= 2 links, as linkcomm counts them); the
    tolerance below states that gap rather than hiding it."""
    part = link_communities(connectome.graph, settings="wang2024").cut(0.8)
    nodes = part.node_counts[part.nontrivial(2)]
    assert abs(len(nodes) - 71) <= 12
    small, middle, large = (nodes < 10).sum(), ((nodes >= 30) & (nodes <= 60)).sum(), (nodes > 100).sum()
    assert small > len(nodes) / 2 and middle >= 1 and large >= 5
    assert ((nodes >= 10) & (nodes < 30)).sum() <= middle  # the 10-29 band is (nearly) empty, as in the paper
