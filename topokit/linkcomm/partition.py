"""A cut of the link dendrogram: link communities and the overlapping node communities they induce."""

from __future__ import annotations

from dataclasses import dataclass
from functools import cached_property

import numpy as np
import scipy.sparse as sp

from topokit.errors import ConstraintError
from topokit.graph import Graph
from topokit.linkcomm.connectedness import community_connectedness
from topokit.linkcomm.density import cluster_term, density_of_labels
from topokit.linkcomm.links import LinkSet
from topokit.validation import check_choice

PLOTS = ("participation", "connectedness")


def canonical_labels(raw: np.ndarray) -> np.ndarray:
    """Relabel clusters 0..k-1, largest first, equal sizes by their first link."""
    _, first, inverse, counts = np.unique(raw, return_index=True, return_inverse=True, return_counts=True)
    order = np.lexsort((first, -counts))
    rank = np.empty(len(order), np.int64)
    rank[order] = np.arange(len(order))
    return rank[inverse.ravel()]


@dataclass(frozen=True, eq=False)
class Partition:
    """Link communities at one cut height: ``labels[e]`` is link ``e``'s cluster (0 = largest).

    A node belongs to every community one of its links is in (overlapping node communities).
    """

    graph: Graph
    link_set: LinkSet
    labels: np.ndarray
    height: float
    directed_density: bool

    @property
    def links(self) -> tuple[np.ndarray, np.ndarray]:
        return self.link_set.sources, self.link_set.targets

    @cached_property
    def sizes(self) -> np.ndarray:
        """Links per cluster."""
        return np.bincount(self.labels, minlength=self.n_clusters)

    @property
    def n_clusters(self) -> int:
        return int(self.labels.max()) + 1

    @cached_property
    def _membership(self) -> sp.csc_array:
        ls = self.link_set
        data = np.ones(2 * ls.m, dtype=bool)
        member = sp.csc_array((data, (np.r_[ls.sources, ls.targets], np.r_[self.labels, self.labels])),
                              shape=(ls.n_nodes, self.n_clusters))
        member.sum_duplicates()
        member.sort_indices()
        return member

    @cached_property
    def node_sets(self) -> list[np.ndarray]:
        """Node indices of each cluster (sorted), clusters in label order."""
        mem = self._membership
        return [mem.indices[mem.indptr[c]:mem.indptr[c + 1]].astype(np.int64) for c in range(self.n_clusters)]

    @cached_property
    def node_counts(self) -> np.ndarray:
        return np.diff(self._membership.indptr)

    @cached_property
    def participation(self) -> np.ndarray:
        """Dense nodes x clusters boolean matrix: node v has a link in cluster c."""
        return self._membership.toarray()

    def membership(self, clusters=None) -> sp.csc_array:
        """The participation matrix as a sparse nodes x clusters array (optionally some clusters only)."""
        return self._membership if clusters is None else self._membership[:, np.asarray(clusters)]

    @cached_property
    def partition_density(self) -> float:
        return density_of_labels(self.link_set, self.labels, self.directed_density)

    def link_densities(self) -> np.ndarray:
        """Each cluster's own density (m_c - n_c + 1) / (max_c - n_c + 1) (0 for <= 2 nodes)."""
        real = np.bincount(self.labels[~self.link_set.is_loop], minlength=self.n_clusters)
        per_link = cluster_term(real, self.node_counts, self.directed_density)
        factor = 1.0 if self.directed_density else 2.0
        return np.divide(factor * per_link, real, out=np.zeros(self.n_clusters), where=real > 0)

    def connectedness(self) -> np.ndarray:
        """Community connectedness C_i (Eq. 4) of every cluster."""
        ls = self.link_set
        return community_connectedness(ls.sources, ls.targets, self.labels, ls.n_nodes)

    def nontrivial(self, min_links: int = 2) -> np.ndarray:
        """Cluster ids with at least ``min_links`` links (linkcomm counts clusters of >= 2 links)."""
        return np.flatnonzero(self.sizes >= min_links)

    def cluster_graph(self, k: int) -> Graph:
        """Cluster ``k``'s links as a :class:`Graph` over the nodes they touch (weights, roles kept)."""
        if not 0 <= k < self.n_clusters:
            raise ConstraintError(f"cluster {k} does not exist; this cut has clusters 0..{self.n_clusters - 1}")
        ls = self.link_set
        sel = self.labels == k
        nodes = self.node_sets[k]
        index = np.full(ls.n_nodes, -1)
        index[nodes] = np.arange(len(nodes))
        s, d, w = index[ls.sources[sel]], index[ls.targets[sel]], ls.weights[sel]
        if not ls.oriented:
            off = s != d
            s, d, w = np.r_[s, d[off]], np.r_[d, s[off]], np.r_[w, w[off]]
        adj = sp.csr_array((w, (s, d)), shape=(len(nodes), len(nodes)))
        g = self.graph
        roles = None if g.roles is None else tuple(g.roles[i] for i in nodes)
        return Graph(adj, nodes=tuple(g.nodes[i] for i in nodes), roles=roles, directed=ls.oriented,
                     name=f"{g.name or 'graph'}-cluster{k}")

    def plot(self, ax=None, kind: str = "participation", min_links: int = 2):
        """Figure 2's panels of this cut: ``participation`` (nodes x clusters) or ``connectedness``
        (Eq. 4 against community size), for clusters of >= ``min_links`` links; returns the Axes."""
        from topokit.linkcomm import plots

        draw = {"participation": plots.plot_participation, "connectedness": plots.plot_connectedness}
        return draw[check_choice("partition plot", kind, PLOTS)](self, ax=ax, min_links=min_links)

    def to_frame(self):
        """One row per cluster: size in links and nodes, own density, connectedness, node names."""
        import pandas as pd

        names = self.graph.nodes
        return pd.DataFrame({
            "cluster": np.arange(self.n_clusters),
            "n_links": self.sizes,
            "n_nodes": self.node_counts,
            "link_density": self.link_densities(),
            "connectedness": self.connectedness(),
            "nodes": [";".join(names[i] for i in ns) for ns in self.node_sets],
        })

    def links_frame(self):
        """One row per link: source, target, weight and cluster."""
        import pandas as pd

        ls, names = self.link_set, np.asarray(self.graph.nodes, dtype=object)
        return pd.DataFrame({"source": names[ls.sources], "target": names[ls.targets], "weight": ls.weights,
                             "cluster": self.labels})

    def participation_frame(self, min_links: int = 1):
        """The participation matrix (clusters of >= ``min_links`` links), node names as rows."""
        import pandas as pd

        keep = self.nontrivial(min_links)
        return pd.DataFrame(self.membership(keep).toarray().astype(np.int8), index=list(self.graph.nodes),
                            columns=keep)

    def __repr__(self) -> str:
        return (f"Partition(height={self.height:.4g}, {self.n_clusters} clusters, "
                f"{len(self.nontrivial())} with >= 2 links, D={self.partition_density:.4f})")
