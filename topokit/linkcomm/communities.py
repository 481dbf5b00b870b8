"""``link_communities``: the whole Ahn et al. (2010) link clustering of a graph, as one result.

Links are clustered by the similarity of the links they share a node with (Eq. 1-2), merged into
a dendrogram (Algorithm 1, single or average linkage), and every cut of the dendrogram is scored
by partition density (Eq. 3). Heights follow linkcomm: height = 1 - similarity; a cut at ``h``
keeps every merge with height <= h. The graph is analysed in canonical node order (sorted names,
:func:`~topokit.linkcomm.links.canonical_order`) with sums in a fixed order, so the partition does
not depend on the order of the nodes in a file nor on the number of BLAS threads.
"""

from __future__ import annotations

from dataclasses import dataclass, replace
from functools import cached_property
from numbers import Real

import numpy as np

from topokit.errors import ConstraintError
from topokit.graph import Graph
from topokit.linkcomm.dendrogram import LINKAGES, link_dendrogram
from topokit.linkcomm.density import density_after_merges
from topokit.linkcomm.links import COMBINE_RULES, MODES, LinkSet, in_canonical_order, select_links
from topokit.linkcomm.partition import Partition, canonical_labels
from topokit.linkcomm.similarity import DIAGONALS, SIMILARITIES, link_similarities
from topokit.validation import Boolean, GraphLike, Interval, Options, check_number, validate_params

DEFAULTS = dict(linkage="single", similarity="tanimoto", diagonal="mean", mode="directed",
                self_loops=False, dirweight=0.5, combine="mean", ties="finest")
TIE_RULES = ("finest", "coarsest")
TIE_TOLERANCE = 1e-12  # levels whose D is this close to the maximum are tied (float sums of one value)

#: Named settings. ``wang2024`` is the setting closest to the paper's "71 clusters at height 0.8,
#: concentrated in < 10, 30-60 and > 100 nodes" on the Oh 2014 ipsilateral matrix (all non-zero
#: cells): 81 clusters of >= 2 links, 60 of them < 10 nodes, 2 of 30-60, 10 > 100 (the full table of
#: settings tried: ``python -m bench.linkcomm --part paper``). It is what linkcomm R's
#: getLinkCommunities(directed=TRUE) computes on this graph, since above 10^4 links linkcomm
#: silently uses single linkage;
#: ``ahn2010`` is the authors' reference code (undirected, reciprocal weights combined by max, the
#: max-D tie going to the coarsest level: its ``>=``); ``linkcomm`` is linkcomm R's
#: getLinkCommunities(directed=TRUE) on a graph of at most 10^4 links (above that linkcomm silently
#: switches to single linkage). Both linkcomm settings break max-D ties as R's ``which.max``: finest.
SETTINGS = {
    "ahn2010": dict(linkage="single", similarity="tanimoto", diagonal="mean", mode="undirected",
                    combine="max", ties="coarsest"),
    "linkcomm": dict(linkage="average", similarity="tanimoto", diagonal="one", mode="linkcomm"),
    "wang2024": dict(linkage="single", similarity="tanimoto", diagonal="one", mode="linkcomm"),
}


@dataclass(frozen=True, eq=False)
class LinkCommunities:
    """The link dendrogram of a graph and its partition density at every merge.

    ``dendrogram`` is a scipy linkage matrix over the links in ``links`` order; ``partition_density[t]``
    is D after merge ``t``; ``best_height`` is the height of the max-D cut. Only complete levels
    count (all merges of one height applied together); among levels tied at the maximal D (within
    ``TIE_TOLERANCE``) ``settings["ties"]`` decides: ``"finest"``, the lowest height (linkcomm R's
    ``which.max`` [2]_), or ``"coarsest"``, the highest (the authors' code [1]_, ``if D >= best``).
    Made by :func:`link_communities`; cut it with :meth:`cut`.

    Parameters
    ----------
    graph : Graph
        The graph clustered.
    link_set : LinkSet
        Its links, in dendrogram leaf numbering, with the graph's own node indices.
    dendrogram : numpy.ndarray, shape (m - 1, 4)
        The linkage matrix (:func:`scipy.cluster.hierarchy.linkage` layout), height = 1 - similarity.
    partition_density : numpy.ndarray, shape (m - 1,)
        D (Eq. 3 of Wang et al. 2024 [3]_) after each merge.
    settings : dict
        The resolved settings (``linkage``, ``similarity``, ``diagonal``, ``mode``, ``self_loops``,
        ``dirweight``, ``combine``, ``ties``).

    See Also
    --------
    Partition : One cut of the dendrogram.

    References
    ----------
    .. [1] Ahn, Y.-Y., Bagrow, J. P. & Lehmann, S. (2010). Link communities reveal multiscale
       complexity in networks. Nature 466, 761-764.
    .. [2] Kalinka, A. T. & Tomancak, P. (2011). linkcomm: an R package for the generation,
       visualization, and analysis of link communities in networks of arbitrary size and type.
       Bioinformatics 27, 2011-2012.
    .. [3] Wang, Y. et al. (2024). Brain topology improved spiking neural network for efficient
       reinforcement learning of continuous control. Front. Neurosci. 18:1325062.

    Examples
    --------
    Two triangles sharing node c (a bowtie): the max-D cut finds the two triangles, each a clique,
    so D = 1.

    >>> import topokit
    >>> from topokit.examples import bowtie
    >>> g = bowtie()
    >>> lc = topokit.link_communities(g)
    >>> lc.best_height, lc.best_density
    (0.4, 1.0)
    >>> lc.to_frame()
       height  partition_density  n_clusters
    0     0.0           0.000000           4
    1     0.4           1.000000           2
    2     0.8           0.333333           1
    """

    graph: Graph
    link_set: LinkSet
    dendrogram: np.ndarray
    partition_density: np.ndarray
    settings: dict

    @property
    def links(self) -> tuple[np.ndarray, np.ndarray]:
        """``(sources, targets)`` node indices of the m links, in the order used by the dendrogram."""
        return self.link_set.sources, self.link_set.targets

    @property
    def weights(self) -> np.ndarray:
        """The weights of the m links, in :attr:`links` order."""
        return self.link_set.weights

    @property
    def n_links(self) -> int:
        """Number of links clustered (m)."""
        return self.link_set.m

    @property
    def heights(self) -> np.ndarray:
        """Merge heights (1 - similarity), non-decreasing."""
        return self.dendrogram[:, 2]

    @property
    def directed_density(self) -> bool:
        """Whether D is taken against the directed maximum n(n - 1) (``mode="directed"``)."""
        return self.link_set.mode == "directed"

    @cached_property
    def levels(self) -> tuple[np.ndarray, np.ndarray]:
        """Distinct cut heights and D after all merges of each height: the D(h) step curve."""
        h = self.heights
        last = np.flatnonzero(np.r_[h[1:] != h[:-1], True])
        return h[last], self.partition_density[last]

    @cached_property
    def best_height(self) -> float:
        heights, dens = self.levels
        tied = np.flatnonzero(dens >= dens.max() - TIE_TOLERANCE)
        return float(heights[tied[0] if self.settings["ties"] == "finest" else tied[-1]])

    @property
    def best_density(self) -> float:
        """The maximal partition density, D at :attr:`best_height`."""
        return self.density_at(self.best_height)

    def density_at(self, height: float) -> float:
        """D of the cut at ``height`` (0 below the first merge: all links apart).

        Parameters
        ----------
        height : float
            The cut height, 1 - similarity; merges at heights <= it are applied.

        Returns
        -------
        float
            The partition density of that cut.

        Examples
        --------
        >>> import topokit
        >>> from topokit.examples import bowtie
        >>> g = bowtie()
        >>> topokit.link_communities(g).density_at(0.8)  # one cluster: 2/6 * 6 (6 - 5 + 1) / (3 * 4)
        0.3333333333333333
        """
        idx = int(np.searchsorted(self.heights, height, side="right")) - 1
        return 0.0 if idx < 0 else float(self.partition_density[idx])

    def cut(self, height: float | None = None) -> Partition:
        """Link communities at ``height`` in [0, 1] (None: the max-D cut), merges with height <= it kept.

        Parameters
        ----------
        height : float, optional
            The cut height, 1 - similarity, in [0, 1] (the paper cuts at 0.8); default
            :attr:`best_height`.

        Returns
        -------
        Partition
            The link communities of the cut, clusters numbered largest first.

        Raises
        ------
        ConstraintError
            If ``height`` is not a finite number in [0, 1].

        Examples
        --------
        >>> import topokit
        >>> from topokit.examples import bowtie
        >>> g = bowtie()
        >>> part = topokit.link_communities(g).cut()
        >>> part.labels, [g.nodes[i] for i in part.node_sets[1]]
        (array([0, 0, 0, 1, 1, 1]), ['c', 'd', 'e'])
        """
        if height is None:
            height = self.best_height
        try:
            value = np.nan if isinstance(height, bool) else float(height)
        except (TypeError, ValueError):
            value = np.nan
        if not np.isfinite(value):
            raise ConstraintError(f"cut height must be a finite number, got {height!r}")
        height = check_number("cut height (1 - similarity)", value, low=0, high=1)
        from scipy.cluster.hierarchy import fcluster

        raw = fcluster(self.dendrogram, t=height, criterion="distance")
        return Partition(self.graph, self.link_set, canonical_labels(raw), height, self.directed_density)

    def to_frame(self):
        """The D(h) curve as a table: height, partition density, number of clusters.

        Returns
        -------
        pandas.DataFrame
            One row per distinct merge height: ``height``, ``partition_density`` after every merge
            of that height, ``n_clusters`` (links apart counted as clusters of one).
        """
        import pandas as pd

        heights, dens = self.levels
        last = np.searchsorted(self.heights, heights, side="right")
        return pd.DataFrame({"height": heights, "partition_density": dens, "n_clusters": self.n_links - last})

    def plot(self, height: float | None = None, **kwargs):
        """The paper's Figure 2: dendrogram with D(h), participation, connectedness vs size.

        Three panels, so the one plot that returns a Figure rather than an Axes.

        Parameters
        ----------
        height : float, optional
            The cut drawn and used for the two partition panels; default :attr:`best_height`.
        **kwargs
            Passed to :func:`topokit.linkcomm.plots.figure2` (e.g. ``min_links``).

        Returns
        -------
        matplotlib.figure.Figure
            The figure (made without pyplot).
        """
        from topokit.linkcomm.plots import figure2

        return figure2(self, height=height, **kwargs)

    def __repr__(self) -> str:
        s = self.settings
        return (f"LinkCommunities({self.graph!r}, {self.n_links} links, {s['linkage']} linkage, "
                f"mode={s['mode']!r}, best height {self.best_height:.4g}, D={self.best_density:.4f})")


def _resolve(named, options: dict) -> dict:
    settings = dict(DEFAULTS)
    if named is not None:
        settings.update(SETTINGS[named])
    settings.update({k: v for k, v in options.items() if v is not None})
    return settings


@validate_params(graph=GraphLike(), settings=Options(SETTINGS, "link-community settings", none_ok=True),
                 linkage=Options(LINKAGES, "linkage", none_ok=True),
                 similarity=Options(SIMILARITIES, "similarity", none_ok=True),
                 diagonal=Options(DIAGONALS, "diagonal convention", none_ok=True),
                 mode=Options(MODES, "mode", none_ok=True), self_loops=Boolean(none_ok=True),
                 dirweight=Interval(Real, 0, 1, none_ok=True), combine=Options(COMBINE_RULES, "combine rule", none_ok=True),
                 ties=Options(TIE_RULES, "ties", none_ok=True), progress=Boolean())
def link_communities(graph, settings: str | None = None, *, linkage: str | None = None,
                     similarity: str | None = None, diagonal: str | None = None, mode: str | None = None,
                     self_loops: bool | None = None, dirweight: float | None = None,
                     combine: str | None = None, ties: str | None = None,
                     progress: bool = False) -> LinkCommunities:
    r"""Link communities of ``graph`` (anything :func:`topokit.as_graph` accepts).

    Ahn et al.'s link clustering [1]_ as Wang et al. 2024 use it [2]_ (Eq. 1-3, Algorithm 1): the
    similarity of two links sharing a node k is the Tanimoto coefficient of their other ends'
    weight vectors (Eq. 1-2)

    .. math:: S(e_{ik}, e_{jk}) = \frac{a_i \cdot a_j}{|a_i|^2 + |a_j|^2 - a_i \cdot a_j},

    links are merged by decreasing similarity into a dendrogram (height = 1 - S), and every cut is
    scored by the partition density (Eq. 3)

    .. math:: D = \frac{2}{M} \sum_c m_c \frac{m_c - n_c + 1}{(n_c - 2)(n_c - 1)}.

    Defaults: ``linkage="single"``, ``similarity="tanimoto"``, ``diagonal="mean"``,
    ``mode="directed"``, ``self_loops=False``, ``dirweight=0.5``, ``combine="mean"`` (how the two
    weights of a reciprocal pair combine in ``undirected`` mode), ``ties="finest"`` (the max-D tie
    rule, see :class:`LinkCommunities`). ``settings`` (``"wang2024"``,
    ``"ahn2010"``, ``"linkcomm"``: a named entry of :data:`SETTINGS`) sets several at once; explicit arguments override it. A graph
    whose links fall into separate components is fine: the components join at height 1.

    Parameters
    ----------
    graph : Graph or graph-like
        The graph; anything :func:`topokit.as_graph` reads. At least 2 links are needed.
    settings : {"wang2024", "ahn2010", "linkcomm"}, optional
        A named set of the options below (see :data:`SETTINGS`; ``"wang2024"`` reproduces the
        paper's cluster sizes on the Oh 2014 matrix, ``"linkcomm"`` is linkcomm R [3]_); default
        None, the defaults above.
    linkage : {"single", "average"}, optional
        Ahn's single linkage, or UPGMA (linkcomm R's default).
    similarity : {"tanimoto", "jaccard"}, optional
        Weighted Tanimoto (Eq. 1), or the Jaccard index of inclusive neighbourhoods (unit weights).
    diagonal : {"mean", "one"}, optional
        The self-term of a node's weight vector: the mean weight of its links (Eq. 2, Ahn's code)
        or 1 (linkcomm R).
    mode : {"directed", "linkcomm", "undirected"}, optional
        Which links are clustered and how direction enters the similarity
        (:mod:`topokit.linkcomm.links`, :mod:`topokit.linkcomm.similarity`).
    self_loops : bool, optional
        Cluster self-loops as links (not in ``linkcomm`` mode).
    dirweight : float, optional
        In [0, 1]: the factor on similarities through links of opposite orientation.
    combine : {"mean", "max", "sum", "first"}, optional
        How a reciprocal pair's two weights combine in ``undirected`` mode.
    ties : {"finest", "coarsest"}, optional
        Which of several levels tied at the maximal D is :attr:`LinkCommunities.best_height`.
    progress : bool, default False
        Show a progress bar while merging.

    Returns
    -------
    LinkCommunities
        The dendrogram and D after every merge; ``.cut(height)`` gives a :class:`Partition`.

    Raises
    ------
    EmptyGraphError
        If the graph has fewer than 2 links in the chosen mode.
    UnknownNameError
        If a setting or option value is unknown (the message lists the closest ones).
    ConstraintError
        If ``dirweight`` is outside [0, 1], or ``self_loops=True`` with ``mode="linkcomm"``.

    See Also
    --------
    topokit.select : Candidate topologies from the cuts of this hierarchy.

    References
    ----------
    .. [1] Ahn, Y.-Y., Bagrow, J. P. & Lehmann, S. (2010). Link communities reveal multiscale
       complexity in networks. Nature 466, 761-764.
    .. [2] Wang, Y. et al. (2024). Brain topology improved spiking neural network for efficient
       reinforcement learning of continuous control. Front. Neurosci. 18:1325062.
    .. [3] Kalinka, A. T. & Tomancak, P. (2011). linkcomm: an R package for the generation,
       visualization, and analysis of link communities in networks of arbitrary size and type.
       Bioinformatics 27, 2011-2012.

    Examples
    --------
    Two triangles sharing node c. Links a-b and a-c meet at a; b's inclusive neighbourhood is
    {a, b, c}, c's is all five nodes, so S = 3 / (3 + 5 - 3) = 0.6 (height 0.4). Links c-a and c-d
    meet at c: S(a, d) = 1 / (3 + 3 - 1) = 0.2 (height 0.8). The cut at 0.4 leaves the two
    triangles, each a clique: D = (2/6)(3 + 3)(1)/(1 * 2) = 1.

    >>> import topokit
    >>> from topokit.examples import bowtie
    >>> g = bowtie()
    >>> lc = topokit.link_communities(g)
    >>> lc
    LinkCommunities(Graph('bowtie', 5 nodes, 6 edges, undirected), 6 links, single linkage, mode='undirected', best height 0.4, D=1.0000)
    >>> lc.cut(0.4).to_frame()[["n_links", "n_nodes", "nodes"]]
       n_links  n_nodes  nodes
    0        3        3  a;b;c
    1        3        3  c;d;e
    >>> topokit.link_communities(g, settings="linkcomm").settings["linkage"]
    'average'
    """
    s = _resolve(settings, dict(linkage=linkage, similarity=similarity, diagonal=diagonal, mode=mode,
                              self_loops=self_loops, dirweight=dirweight, combine=combine, ties=ties))
    canonical, original = in_canonical_order(graph)
    links = select_links(canonical, s["mode"], self_loops=bool(s["self_loops"]), combine=s["combine"])
    s["mode"] = links.mode
    pairs = link_similarities(links, s["similarity"], s["diagonal"], float(s["dirweight"]))
    Z = link_dendrogram(links.m, pairs, s["linkage"], progress=progress)
    links = replace(links, sources=original[links.sources], targets=original[links.targets])
    dens = density_after_merges(Z, links, directed=links.mode == "directed")
    return LinkCommunities(graph, links, Z, dens, s)
