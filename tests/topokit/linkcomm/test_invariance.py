"""Same graph, same answer: link communities under node permutations and BLAS thread counts, the
canonical link of a reciprocal pair in linkcomm mode, and the max-D tie rules against the heap-based
reference implementation of Ahn et al.'s algorithm (tests/support/ahn_reference.py)."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from topokit import EmptyGraphError, Graph
from topokit.errors import UnknownNameError
from topokit.linkcomm import SETTINGS, link_communities, select_links
from topokit.linkcomm.links import canonical_order
from topokit.linkcomm.similarity import link_similarities

MODES = ("directed", "linkcomm", "undirected")


def labeled_partition(lc, height):
    """The cut at ``height`` as a set of clusters, each a set of (source name, target name) links."""
    part = lc.cut(height)
    names = np.asarray(lc.graph.nodes)
    src, dst = names[lc.links[0]], names[lc.links[1]]
    return {frozenset(zip(src[part.labels == c], dst[part.labels == c])) for c in range(part.n_clusters)}


@st.composite
def permuted_graphs(draw):
    """A small labeled graph (unit weights half the time: many exact ties) and the same graph with
    its nodes listed in another order."""
    n = draw(st.integers(3, 7))
    mask = np.array(draw(st.lists(st.booleans(), min_size=n * n, max_size=n * n))).reshape(n, n)
    if draw(st.booleans()):
        W = mask.astype(float)
    else:
        W = np.where(mask, np.array(draw(st.lists(st.sampled_from([0.5, 1.0, 2.0, 3.7]), min_size=n * n,
                                                  max_size=n * n))).reshape(n, n), 0.0)
    names = draw(st.sampled_from([[f"r{k}" for k in "qwertyu"[:n]], [str(k) for k in range(0, 3 * n, 3)]]))
    perm = np.array(draw(st.permutations(range(n))))
    return Graph(W, nodes=names), Graph(W[np.ix_(perm, perm)], nodes=[names[p] for p in perm])


@settings(deadline=None, max_examples=60, suppress_health_check=[HealthCheck.filter_too_much])
@given(permuted_graphs(), st.sampled_from([*(dict(mode=m, linkage=k) for m in MODES for k in ("single", "average")),
                                            *(dict(settings=s) for s in SETTINGS),
                                            dict(mode="linkcomm", similarity="jaccard", linkage="average")]),
       st.sampled_from(["finest", "coarsest"]))
def test_every_mode_is_invariant_under_node_order(graphs, options, ties):
    g, shuffled = graphs
    try:
        a = link_communities(g, ties=ties, **options)
    except EmptyGraphError:  # fewer than 2 links: the shuffled graph must fail alike
        with pytest.raises(EmptyGraphError):
            link_communities(shuffled, ties=ties, **options)
        return
    b = link_communities(shuffled, ties=ties, **options)
    assert a.levels[0].tobytes() == b.levels[0].tobytes()  # bit for bit
    assert a.levels[1].tobytes() == b.levels[1].tobytes()
    assert a.best_height == b.best_height
    for h in [*a.levels[0], None]:
        assert labeled_partition(a, h) == labeled_partition(b, h)


def test_linkcomm_keeps_the_link_from_the_first_name_of_a_reciprocal_pair():
    W = np.array([[0, 1.0, 0], [3.0, 0, 2.0], [0, 0, 0]])  # b -> a (1), a -> b (3), a -> c (2)
    for nodes in (["b", "a", "c"], ["c", "a", "b"]):
        idx = [["b", "a", "c"].index(x) for x in nodes]
        lc = link_communities(Graph(W[np.ix_(idx, idx)], nodes=nodes), mode="linkcomm")
        kept = {(lc.graph.nodes[s], lc.graph.nodes[t], w) for s, t, w in zip(*lc.links, lc.weights)}
        assert kept == {("a", "b", 3.0), ("a", "c", 2.0)}


def test_canonical_order_sorts_numbers_as_numbers_and_names_by_code_point():
    assert canonical_order(("10", "9", "-1", "2")).tolist() == [2, 3, 1, 0]
    assert canonical_order(("b", "B", "a10", "a9")).tolist() == [1, 2, 3, 0]
    assert canonical_order(("10", "x", "9")).tolist() == [0, 2, 1]  # one name not a number: all as text


@pytest.mark.parametrize("mode", MODES)
def test_similarities_do_not_depend_on_the_blas_thread_count(mode):
    threadpoolctl = pytest.importorskip("threadpoolctl")
    rng = np.random.default_rng(0)
    n = 300  # large enough for OpenBLAS to split a dense product between threads
    W = rng.random((n, n)) * (rng.random((n, n)) < 0.1)
    links = select_links(Graph(W), mode)
    runs = []
    for threads in (1, 2):
        with threadpoolctl.threadpool_limits(threads):
            runs.append(link_similarities(links, diagonal="one").s)
    assert runs[0].tobytes() == runs[1].tobytes()


# ---------------------------------------------------------------------------------------------
# max-D tie rules
# ---------------------------------------------------------------------------------------------


def test_tie_rules_on_a_path_by_hand():
    # path 0-1-2-3-4, Jaccard: S(01,12) = S(23,34) = 1/4 (h = 3/4), S(12,23) = 1/5 (h = 4/5); every
    # cluster is a tree, so D = 0 at both levels: a tie
    W = np.zeros((5, 5))
    for i in range(4):
        W[i, i + 1] = W[i + 1, i] = 1.0
    g = Graph(W, directed=False)
    finest = link_communities(g, similarity="jaccard")
    coarsest = link_communities(g, similarity="jaccard", ties="coarsest")
    np.testing.assert_allclose(finest.levels[0], [0.75, 0.8])
    np.testing.assert_allclose(finest.levels[1], [0.0, 0.0])
    assert finest.best_height == pytest.approx(0.75) and finest.cut().n_clusters == 2
    assert coarsest.best_height == pytest.approx(0.8) and coarsest.cut().n_clusters == 1


def test_ahn2010_settings_are_the_authors_code():
    assert SETTINGS["ahn2010"]["ties"] == "coarsest" and SETTINGS["ahn2010"]["combine"] == "max"
    W = np.array([[0, 1.0, 0], [3.0, 0, 2.0], [0, 1.0, 0]])
    assert link_communities(W, settings="ahn2010").weights.tolist() == [3.0, 2.0]
    with pytest.raises(UnknownNameError, match="unknown ties 'fine'"):
        link_communities(W, ties="fine")


def _reference_best(curve, rule):
    from topokit.linkcomm.communities import TIE_TOLERANCE

    dens = np.array([d for _, d in curve])
    tied = np.flatnonzero(dens >= dens.max() - TIE_TOLERANCE)
    return curve[tied[0] if rule == "finest" else tied[-1]][0]


def test_max_density_cut_matches_the_heap_reference_under_both_tie_rules():
    from tests.support.ahn_reference import link_clustering

    rng = np.random.default_rng(7)
    differ = checked = 0
    for _ in range(150):
        n = int(rng.integers(4, 9))
        W = (rng.random((n, n)) < 0.45) * rng.choice([1.0, 2.0], size=(n, n))
        np.fill_diagonal(W, 0)
        try:
            lc = {rule: link_communities(W, settings="ahn2010", ties=rule) for rule in ("finest", "coarsest")}
        except EmptyGraphError:  # fewer than 2 links
            continue
        lc_f = lc["finest"]
        curve = link_clustering(*lc_f.links, lc_f.weights, mode="undirected", linkage="single")
        if len({round(h, 9) for h, _ in curve}) != len(curve):
            continue  # the reference splits a level where float heights differ by an ulp
        np.testing.assert_allclose(lc_f.levels[0], [h for h, _ in curve], atol=1e-12)
        np.testing.assert_allclose(lc_f.levels[1], [d for _, d in curve], atol=1e-12)
        for rule, result in lc.items():
            assert result.best_height == pytest.approx(_reference_best(curve, rule), abs=1e-12)
        differ += lc["finest"].best_height != lc["coarsest"].best_height
        checked += 1
    assert checked >= 100 and differ >= 10  # the two rules really disagree on a share of graphs
