"""topokit.select: rule logic on hand-made link-community cuts (a stand-in object with the
link-community contract), then on the real hierarchy of the shipped connectome."""

from dataclasses import dataclass

import numpy as np
import pytest
import scipy.sparse as sp

from topokit import Graph
from topokit.errors import ConstraintError, UnknownNameError
from topokit.selection import jaccard, select


@dataclass
class StandInPartition:
    """What ``lc.cut(h)`` returns, over hand-chosen clusters of links."""

    graph: Graph
    clusters: list  # list of lists of (src name, dst name)
    conn: list
    height: float
    undirected: bool = False

    @property
    def n_clusters(self):
        return len(self.clusters)

    @property
    def node_sets(self):
        return [np.unique(self.graph.indices([x for e in c for x in e])) for c in self.clusters]

    def connectedness(self):
        return np.array(self.conn, dtype=float)

    def cluster_graph(self, k):
        nodes = [self.graph.nodes[i] for i in self.node_sets[k]]
        at = {n: i for i, n in enumerate(nodes)}
        src = [at[s] for s, _ in self.clusters[k]]
        dst = [at[t] for _, t in self.clusters[k]]
        w = [self.graph.weight(s, t) for s, t in self.clusters[k]]
        roles = [self.graph.role_of(n) for n in nodes]
        adj = sp.csr_array((w, (src, dst)), shape=(len(nodes), len(nodes)))
        if self.undirected:
            return Graph(adj.maximum(adj.T), nodes=nodes, roles=roles, directed=False)
        return Graph(adj, nodes=nodes, roles=roles)


class StandInLinkCommunities:
    def __init__(self, graph, cuts, undirected=False):
        self.graph, self.cuts, self.undirected = graph, cuts, undirected  # height -> (clusters, connectedness)

    def cut(self, height):
        clusters, conn = self.cuts[height]
        return StandInPartition(self.graph, clusters, conn, height, self.undirected)


def toy():
    """8 regions: s1 s2 sensory, m1 m2 memory, o1 motor, x1 x2 x3 other; a complete digraph."""
    nodes = ("s1", "s2", "m1", "m2", "o1", "x1", "x2", "x3")
    roles = ("sensory", "sensory", "memory", "memory", "motor", "other", "other", "other")
    w = np.arange(1, 65, dtype=float).reshape(8, 8)
    np.fill_diagonal(w, 0)
    return Graph(w, nodes=nodes, roles=roles, name="toy")


A = [("s1", "m1"), ("m1", "o1"), ("o1", "s1"), ("s2", "m1")]  # 4 nodes: s1 s2 m1 o1, all roles
B = [("x1", "x2"), ("x2", "x3"), ("x3", "x1")]  # no roles at all
C = [("s1", "m2"), ("m2", "x1"), ("x1", "o1"), ("o1", "m2"), ("s2", "x2")]  # 6 nodes, all roles
D = [("m1", "m2"), ("m2", "o1")]  # no sensory


def toy_lc():
    return StandInLinkCommunities(toy(), {0.5: ([A, B, D], [5.0, 1.0, 9.0]), 0.8: ([A, C, B], [5.0, 20.0, 1.0])})


LOOSE = {"n_nodes": (1, 100), "connectedness": (0, 100)}


def test_rules_applied_in_order_with_counts_by_hand():
    sel = select(toy(), heights=(0.5, 0.8), link_communities=toy_lc(), rules={"n_nodes": (3, 6), "connectedness": (0, 10)},
                 edges="cluster")
    report = {r[0]: (r[2], r[3]) for r in sel.report}
    # six (height, cluster) pairs: A, B, D at 0.5; A, C, B at 0.8
    assert report["n_nodes"] == (0, 6)
    assert report["min_sensory"] == (3, 3)  # B twice, D
    assert report["min_memory"] == (0, 3) and report["min_motor"] == (0, 3)
    assert report["connectedness"] == (1, 2)  # C (20)
    assert report["same link set at another height"] == (1, 1)  # A at both heights
    (cand,) = sel.candidates
    assert set(cand.nodes) == {"s1", "s2", "m1", "o1"} and cand.heights == (0.5, 0.8)
    assert (cand.n_sensory, cand.n_memory, cand.n_motor, cand.n_links) == (2, 1, 1, 4)
    assert cand.density == pytest.approx(4 / 12)
    lg = cand.layered
    assert dict(zip(lg.nodes, lg.layers)) == {"s1": "input", "s2": "input", "m1": "hidden", "o1": "motor"}
    # weights come from the source graph: s1 -> m1 is w[0, 2] = 3
    assert lg.to_graph().weight("s1", "m1") == 3.0 and lg.n_edges == 4


def test_induced_candidates_carry_every_edge_among_the_regions():
    sel = select(toy(), heights=(0.5,), link_communities=toy_lc(), rules=LOOSE)
    a = next(c for c in sel if set(c.nodes) == {"s1", "s2", "m1", "o1"})
    assert a.n_links == 4 and a.graph.n_edges == 4  # the cluster itself
    lg = a.layered
    got = {(lg.nodes[s], lg.nodes[t]): w for s, t, w in zip(lg.sources, lg.targets, lg.weights)}
    index = {"s1": 0, "s2": 1, "m1": 2, "o1": 4}
    assert got == {(u, v): 8.0 * index[u] + index[v] + 1 for u in index for v in index if u != v}
    assert a.density == 1.0
    with pytest.raises(UnknownNameError, match="candidate edge mode"):
        select(toy(), link_communities=toy_lc(), edges="all")


def test_ranking_and_overrides():
    lc = toy_lc()
    sel = select(toy(), heights=(0.5, 0.8), link_communities=lc, rules=LOOSE | {"min_sensory": 1}, rank="persistence")
    assert [set(c.nodes) for c in sel] == [{"s1", "s2", "m1", "o1"}, {"s1", "s2", "m2", "x1", "x2", "o1"}]  # A persists
    by_links = select(toy(), heights=(0.5, 0.8), link_communities=lc, rules=LOOSE)  # default: most links first
    assert by_links.best.n_links == 5
    custom = select(toy(), heights=(0.5, 0.8), link_communities=lc, rules=LOOSE, rank=lambda c: -c.n_links)
    assert custom.best.n_links == 4 and [c.rank for c in custom] == [1, 2]
    no_memory = select(toy(), heights=(0.5,), link_communities=lc, rules=LOOSE | {"min_sensory": 0})
    assert {len(c.nodes) for c in no_memory} == {4, 3}  # A and D; B has no memory region
    layered = select(toy(), heights=(0.8,), link_communities=lc, rules=LOOSE, role_to_layer={"memory": "motor"})
    for c in layered:
        lg = c.layered
        assert all(layer == "motor" for node, layer in zip(lg.nodes, lg.layers) if node.startswith(("m", "o")))
    assert select(toy(), heights=(0.8,), link_communities=lc, rules=LOOSE, top=1).candidates[0].rank == 1


def test_ei_ratio_and_density_rules():
    lc = toy_lc()
    # per-edge signs at 70%: A has 4 edges -> 3 exc / 1 inh (ratio 3); C 5 edges -> 4 / 1 (ratio 4)
    sel = select(toy(), heights=(0.8,), link_communities=lc, rules=LOOSE | {"ei_ratio": (3.5, 5)}, edges="cluster")
    assert [c.n_links for c in sel] == [5]
    sel = select(toy(), heights=(0.8,), link_communities=lc, rules=LOOSE | {"density": (0.3, 1)}, edges="cluster")
    assert [c.n_links for c in sel] == [4]  # A: 4/12; C: 5/30


def test_impossible_constraints_name_the_rule():
    with pytest.raises(ConstraintError, match="rule 'connectedness' removed the last"):
        select(toy(), heights=(0.5, 0.8), link_communities=toy_lc(), rules={"n_nodes": (3, 6), "connectedness": (30, 40)})
    with pytest.raises(ConstraintError, match="rule 'n_nodes' removed the last"):
        select(toy(), heights=(0.5,), link_communities=toy_lc(), rules={"n_nodes": (30, 60)})
    with pytest.raises(ConstraintError, match="low <= high"):
        select(toy(), link_communities=toy_lc(), rules={"n_nodes": (60, 30)})
    with pytest.raises(UnknownNameError, match="selection rule 'n_node'.*n_nodes"):
        select(toy(), link_communities=toy_lc(), rules={"n_node": (3, 6)})
    with pytest.raises(UnknownNameError, match="ranking"):
        select(toy(), link_communities=toy_lc(), rank="best")
    with pytest.raises(ConstraintError, match=r"heights must be in \[0, 1\]"):
        select(toy(), link_communities=toy_lc(), heights=(1.5,))


def test_graph_without_motor_or_sensory_or_roles():
    g = toy()
    no_motor = g.with_roles(["sensory", "sensory", "memory", "memory", "other", "other", "other", "other"])
    with pytest.raises(ConstraintError, match="no motor region.*min_motor"):
        select(no_motor, link_communities=toy_lc())
    no_sensory = g.with_roles(["other", "other", "memory", "memory", "motor", "other", "other", "other"])
    with pytest.raises(ConstraintError, match="no sensory region"):
        select(no_sensory, link_communities=toy_lc())
    with pytest.raises(ConstraintError, match="needs node roles"):
        select(Graph(g.adjacency, nodes=g.nodes), link_communities=toy_lc())


def test_overlap_is_jaccard_by_hand():
    from topokit import LayeredGraph

    sel = select(toy(), heights=(0.5, 0.8), link_communities=toy_lc(), rules=LOOSE | {"min_sensory": 1}, edges="cluster",
                 rank="persistence")
    ref = LayeredGraph(("s1", "m1", "o1", "x3"), ("input", "hidden", "motor", "hidden"), [0, 1, 2], [1, 2, 3], [1.0] * 3, [1] * 3)
    table = sel.overlap({"ref": ref})
    first = table.iloc[0]  # A: nodes {s1 s2 m1 o1} vs {s1 m1 o1 x3}: 3 / 5; edges {s1m1 m1o1 o1s1 s2m1} vs {s1m1 m1o1 o1x3}: 2 / 5
    assert first.region_jaccard == pytest.approx(3 / 5) and first.edge_jaccard == pytest.approx(2 / 5)
    assert jaccard(set(), set()) == 1.0 and jaccard({1}, {2}) == 0.0


def test_save_writes_the_candidates_folder(tmp_path):
    import pandas as pd

    from topokit import LayeredGraph

    sel = select(toy(), heights=(0.5, 0.8), link_communities=toy_lc(), rules=LOOSE | {"min_sensory": 1})
    sel.save(tmp_path / "cands")
    names = sorted(p.name for p in (tmp_path / "cands").iterdir())
    stems = [c.layered.name for c in sel]
    assert names == sorted(["rules.csv", "summary.csv", *(f"{s}{x}" for s in stems for x in (".json", ".graphml", ".png"))])
    summary = pd.read_csv(tmp_path / "cands" / "summary.csv")
    assert list(summary.n_links) == [c.n_links for c in sel]
    back = LayeredGraph.load(tmp_path / "cands" / f"{stems[0]}.graphml")
    assert back.edge_set() == sel.best.layered.edge_set()
    assert (tmp_path / "cands" / f"{stems[0]}.png").read_bytes()[:4] == b"\x89PNG"


def test_undirected_clusters_take_both_directions_from_the_source():
    lc = StandInLinkCommunities(toy(), {0.8: ([[("s1", "m1"), ("m1", "o1")]], [5.0])}, undirected=True)
    sel = select(toy(), heights=(0.8,), link_communities=lc, rules=LOOSE, edges="cluster")
    lg = sel.best.layered
    got = {(lg.nodes[s], lg.nodes[t]): w for s, t, w in zip(lg.sources, lg.targets, lg.weights)}
    # toy weights: w[i, j] = 8 i + j + 1 with s1 = 0, m1 = 2, o1 = 4
    assert got == {("s1", "m1"): 3.0, ("m1", "s1"): 17.0, ("m1", "o1"): 21.0, ("o1", "m1"): 35.0}
