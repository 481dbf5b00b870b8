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

    A node belongs to every community one of its links is in (overlapping node communities, Ahn
    et al. 2010 [1]_). Made by :meth:`LinkCommunities.cut`; its figures are those of Wang et al.
    2024 [2]_, Figure 2: partition density (Eq. 3), participation, connectedness (Eq. 4).

    Parameters
    ----------
    graph : Graph
        The graph clustered (its node names and roles label the results).
    link_set : LinkSet
        The links, with the graph's node indices.
    labels : numpy.ndarray of int64, shape (m,)
        Each link's cluster, ``0..k-1``, largest cluster first (ties: by first link).
    height : float
        The cut height, 1 - similarity.
    directed_density : bool
        Whether D counts against the directed maximum ``n_c (n_c - 1)``.

    References
    ----------
    .. [1] Ahn, Y.-Y., Bagrow, J. P. & Lehmann, S. (2010). Link communities reveal multiscale
       complexity in networks. Nature 466, 761-764.
    .. [2] Wang, Y. et al. (2024). Brain topology improved spiking neural network for efficient
       reinforcement learning of continuous control. Front. Neurosci. 18:1325062.

    Examples
    --------
    >>> import topokit
    >>> from topokit.examples import bowtie
    >>> g = bowtie()
    >>> part = topokit.link_communities(g).cut(0.4)
    >>> part
    Partition(height=0.4, 2 clusters, 2 with >= 2 links, D=1.0000)
    >>> part.participation_frame()
       0  1
    a  1  0
    b  1  0
    c  1  1
    d  0  1
    e  0  1
    """

    graph: Graph
    link_set: LinkSet
    labels: np.ndarray
    height: float
    directed_density: bool

    @property
    def links(self) -> tuple[np.ndarray, np.ndarray]:
        """``(sources, targets)`` node indices of the links, in :attr:`labels` order.

        Returns
        -------
        sources, targets : numpy.ndarray of int64
            The links' ends.
        """
        return self.link_set.sources, self.link_set.targets

    @cached_property
    def sizes(self) -> np.ndarray:
        """Links per cluster."""
        return np.bincount(self.labels, minlength=self.n_clusters)

    @property
    def n_clusters(self) -> int:
        """Number of clusters, single links included."""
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
        """The participation matrix as a sparse nodes x clusters array (optionally some clusters only).

        Parameters
        ----------
        clusters : array_like of int, optional
            The cluster ids to keep, as columns in that order; default all.

        Returns
        -------
        scipy.sparse.csc_array of bool, shape (n_nodes, len(clusters))
            True where the node has a link in the cluster.
        """
        return self._membership if clusters is None else self._membership[:, np.asarray(clusters)]

    @cached_property
    def partition_density(self) -> float:
        return density_of_labels(self.link_set, self.labels, self.directed_density)

    def link_densities(self) -> np.ndarray:
        """Each cluster's own density (m_c - n_c + 1) / (max_c - n_c + 1) (0 for <= 2 nodes).

        ``max_c`` is ``n_c (n_c - 1) / 2`` links, or ``n_c (n_c - 1)`` with :attr:`directed_density`;
        a clique has density 1, a tree 0 (Ahn et al. 2010).

        Returns
        -------
        numpy.ndarray of float64, shape (n_clusters,)
            The densities, in cluster order.

        Examples
        --------
        >>> import topokit
        >>> from topokit.examples import bowtie
        >>> g = bowtie()
        >>> part = topokit.link_communities(g).cut(0.4)
        >>> part.link_densities()  # two triangles, each a clique
        array([1., 1.])
        """
        real = np.bincount(self.labels[~self.link_set.is_loop], minlength=self.n_clusters)
        per_link = cluster_term(real, self.node_counts, self.directed_density)
        factor = 1.0 if self.directed_density else 2.0
        return np.divide(factor * per_link, real, out=np.zeros(self.n_clusters), where=real > 0)

    def connectedness(self) -> np.ndarray:
        """Community connectedness C_i (Eq. 4) of every cluster.

        Returns
        -------
        numpy.ndarray of float64, shape (n_clusters,)
            See :func:`~topokit.linkcomm.community_connectedness`.

        Examples
        --------
        >>> import topokit
        >>> from topokit.examples import bowtie
        >>> g = bowtie()
        >>> part = topokit.link_communities(g).cut(0.4)
        >>> part.connectedness() * 18  # n = 3, e_w = 3, e_b = 2, mean degree 12/5
        array([5., 5.])
        """
        ls = self.link_set
        return community_connectedness(ls.sources, ls.targets, self.labels, ls.n_nodes)

    def nontrivial(self, min_links: int = 2) -> np.ndarray:
        """Cluster ids with at least ``min_links`` links (linkcomm counts clusters of >= 2 links).

        Parameters
        ----------
        min_links : int, default 2
            The fewest links a cluster must have.

        Returns
        -------
        numpy.ndarray of int64
            Cluster ids, ascending.
        """
        return np.flatnonzero(self.sizes >= min_links)

    def cluster_graph(self, k: int) -> Graph:
        """Cluster ``k``'s links as a :class:`Graph` over the nodes they touch (weights, roles kept).

        Parameters
        ----------
        k : int
            The cluster id, ``0..n_clusters - 1``.

        Returns
        -------
        Graph
            Directed when the links are (``directed``/``linkcomm`` modes), else undirected; named
            ``"<graph>-cluster<k>"``.

        Raises
        ------
        ConstraintError
            If there is no cluster ``k``.

        Examples
        --------
        >>> import topokit
        >>> from topokit.examples import bowtie
        >>> g = bowtie()
        >>> part = topokit.link_communities(g).cut(0.4)
        >>> part.cluster_graph(1).nodes
        ('c', 'd', 'e')
        """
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
        """Figure 2's panels of this cut: ``participation`` (nodes x clusters) or ``connectedness``.

        ``connectedness`` draws Eq. 4 against community size. Only clusters of >= ``min_links``
        links are drawn.

        Parameters
        ----------
        ax : matplotlib.axes.Axes, optional
            Where to draw; default a new figure's axes (through pyplot).
        kind : {"participation", "connectedness"}, default "participation"
            Which panel.
        min_links : int, default 2
            The smallest cluster drawn, in links.

        Returns
        -------
        matplotlib.axes.Axes
            The axes drawn on.

        Raises
        ------
        UnknownNameError
            If ``kind`` is neither panel.
        """
        from topokit.linkcomm import plots

        draw = {"participation": plots.plot_participation, "connectedness": plots.plot_connectedness}
        return draw[check_choice("partition plot", kind, PLOTS)](self, ax=ax, min_links=min_links)

    def to_frame(self):
        """One row per cluster: size in links and nodes, own density, connectedness, node names.

        Returns
        -------
        pandas.DataFrame
            Columns ``cluster``, ``n_links``, ``n_nodes``, ``link_density``, ``connectedness`` and
            ``nodes`` (names joined by ``;``).
        """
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
        """One row per link: source, target, weight and cluster.

        Returns
        -------
        pandas.DataFrame
            Columns ``source``, ``target`` (node names), ``weight``, ``cluster``.
        """
        import pandas as pd

        ls, names = self.link_set, np.asarray(self.graph.nodes, dtype=object)
        return pd.DataFrame({"source": names[ls.sources], "target": names[ls.targets], "weight": ls.weights,
                             "cluster": self.labels})

    def participation_frame(self, min_links: int = 1):
        """The participation matrix (clusters of >= ``min_links`` links), node names as rows.

        Parameters
        ----------
        min_links : int, default 1
            The smallest cluster kept, in links.

        Returns
        -------
        pandas.DataFrame
            0/1 (int8), one row per node, one column per kept cluster id.
        """
        import pandas as pd

        keep = self.nontrivial(min_links)
        return pd.DataFrame(self.membership(keep).toarray().astype(np.int8), index=list(self.graph.nodes),
                            columns=keep)

    def __repr__(self) -> str:
        return (f"Partition(height={self.height:.4g}, {self.n_clusters} clusters, "
                f"{len(self.nontrivial())} with >= 2 links, D={self.partition_density:.4f})")
