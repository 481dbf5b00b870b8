"""topokit.select on the shipped connectome: every candidate re-checked from the raw matrix and the
role table, the rule report adds up, and the overlap with the paper's NET-31/46/49 reached so far."""

import numpy as np
import pytest

from topokit.linkcomm import link_communities
from topokit.selection import DEFAULT_HEIGHTS, select

import atlas
from atlas import presets

LAYER = {"sensory": "input", "motor": "motor", "memory": "hidden", "other": "hidden"}


@pytest.fixture(scope="module")
def shipped(connectome):
    graph = connectome.graph
    lc = link_communities(graph, "wang2024")
    return graph, lc, select(graph, link_communities=lc)


@pytest.fixture(scope="module")
def raw(oh2014_ipsi):
    w, names = oh2014_ipsi
    table = atlas.regions()
    return w, names, dict(zip(table.acronym, table.role))


def naive_connectedness(src, dst, labels, k):
    """Eq. 4 by its definition: C = n(n-1) e_b / (2 e_w n d), e_b = other communities' links touching
    the community's nodes, d = 2M / (nodes with a link)."""
    inside = labels == k
    nodes = set(src[inside]) | set(dst[inside])
    e_w = inside.sum()
    e_b = sum(1 for s, t, x in zip(src, dst, inside) if not x and (s in nodes or t in nodes))
    d = 2 * len(src) / len(set(src) | set(dst))
    n = len(nodes)
    return n * (n - 1) * e_b / (2 * e_w * n * d)


def test_every_candidate_obeys_the_rules_checked_from_raw_data(shipped, raw):
    graph, lc, sel = shipped
    w, names, role = raw
    assert len(sel) > 10
    src, dst = lc.links
    for c in sel:
        assert 30 <= c.n_nodes <= 60
        roles = [role[a] for a in c.nodes]
        assert (roles.count("sensory"), roles.count("memory"), roles.count("motor")) == (c.n_sensory, c.n_memory, c.n_motor)
        assert min(c.n_sensory, c.n_memory, c.n_motor) >= 1
        labels = lc.cut(c.height).labels
        inside = labels == c.cluster
        assert {graph.nodes[i] for i in np.r_[src[inside], dst[inside]]} == set(c.nodes)
        assert c.connectedness == pytest.approx(naive_connectedness(src, dst, labels, c.cluster))
        assert 10 <= c.connectedness <= 40
        lg = c.layered
        assert lg.layers == tuple(LAYER[r] for r in roles)
        idx = [names.index(a) for a in lg.nodes]
        sub = w[np.ix_(idx, idx)].copy()
        np.fill_diagonal(sub, 0)
        expected = {(lg.nodes[i], lg.nodes[j]): sub[i, j] for i, j in zip(*np.nonzero(sub))}
        assert dict(zip(zip((lg.nodes[s] for s in lg.sources), (lg.nodes[t] for t in lg.targets)), lg.weights)) == expected


def test_report_accounts_for_every_cluster(shipped):
    _, lc, sel = shipped
    total = sum(lc.cut(h).n_clusters for h in DEFAULT_HEIGHTS)
    rows = sel.report
    assert sum(r[2] for r in rows) + len(sel) == total
    assert rows[-1][3] == len(sel)
    assert 0.8 in sel.heights


def test_overlap_with_the_papers_networks_does_not_regress(shipped):
    """The figures reached by the default search (wang2024 link communities, paper rules, links
    ranking, induced edges): best Jaccard among the top 10 candidates. They are modest because the
    30-60-node link communities of this hierarchy are not the paper's picks (see topokit.select)."""
    _, _, sel = shipped
    refs = {name: presets.preset(name) for name in presets.PRESETS}
    table = sel.overlap(refs, top=10)
    best = table.groupby("reference")[["region_jaccard", "edge_jaccard"]].max()
    reached = {"NET-31": (0.33, 0.12), "NET-46": (0.27, 0.10), "NET-49": (0.28, 0.12)}
    for name, (regions, edges) in reached.items():
        assert best.loc[name, "region_jaccard"] >= regions, (name, best.loc[name].to_dict())
        assert best.loc[name, "edge_jaccard"] >= edges, (name, best.loc[name].to_dict())
