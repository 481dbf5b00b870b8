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

import numpy as np

from topokit.convert import as_graph
from topokit.errors import ConstraintError
from topokit.graph import Graph
from topokit.linkcomm.dendrogram import LINKAGES, link_dendrogram
from topokit.linkcomm.density import density_after_merges
from topokit.linkcomm.links import MODES, LinkSet, in_canonical_order, select_links
from topokit.linkcomm.partition import Partition, canonical_labels
from topokit.linkcomm.similarity import DIAGONALS, SIMILARITIES, link_similarities
from topokit.validation import check_choice, check_number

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
    ``which.max``), or ``"coarsest"``, the highest (the authors' code, ``if D >= best``).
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
        return self.link_set.weights

    @property
    def n_links(self) -> int:
        return self.link_set.m

    @property
    def heights(self) -> np.ndarray:
        """Merge heights (1 - similarity), non-decreasing."""
        return self.dendrogram[:, 2]

    @property
    def directed_density(self) -> bool:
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
        return self.density_at(self.best_height)

    def density_at(self, height: float) -> float:
        """D of the cut at ``height`` (0 below the first merge: all links apart)."""
        idx = int(np.searchsorted(self.heights, height, side="right")) - 1
        return 0.0 if idx < 0 else float(self.partition_density[idx])

    def cut(self, height: float | None = None) -> Partition:
        """Link communities at ``height`` in [0, 1] (None: the max-D cut), merges with height <= it kept."""
        if height is None:
            height = self.best_height
        try:
            value = float(height)
        except (TypeError, ValueError):
            value = np.nan
        if not np.isfinite(value):
            raise ConstraintError(f"cut height must be a finite number, got {height!r}")
        height = check_number("cut height (1 - similarity)", value, low=0, high=1)
        from scipy.cluster.hierarchy import fcluster

        raw = fcluster(self.dendrogram, t=height, criterion="distance")
        return Partition(self.graph, self.link_set, canonical_labels(raw), height, self.directed_density)

    def to_frame(self):
        """The D(h) curve as a table: height, partition density, number of clusters."""
        import pandas as pd

        heights, dens = self.levels
        last = np.searchsorted(self.heights, heights, side="right")
        return pd.DataFrame({"height": heights, "partition_density": dens, "n_clusters": self.n_links - last})

    def plot(self, height: float | None = None, **kwargs):
        """The paper's Figure 2 (dendrogram with D(h), participation, connectedness vs size): three
        panels, so the one plot that returns a Figure rather than an Axes."""
        from topokit.linkcomm.plots import figure2

        return figure2(self, height=height, **kwargs)

    def __repr__(self) -> str:
        s = self.settings
        return (f"LinkCommunities({self.graph!r}, {self.n_links} links, {s['linkage']} linkage, "
                f"mode={s['mode']!r}, best height {self.best_height:.4g}, D={self.best_density:.4f})")


def _resolve(named, options: dict) -> dict:
    settings = dict(DEFAULTS)
    if named is not None:
        check_choice("link-community settings", named, SETTINGS)
        settings.update(SETTINGS[named])
    settings.update({k: v for k, v in options.items() if v is not None})
    for key, known in (("linkage", LINKAGES), ("similarity", SIMILARITIES), ("diagonal", DIAGONALS),
                       ("mode", MODES), ("ties", TIE_RULES)):
        check_choice(key, settings[key], known)
    check_number("dirweight", settings["dirweight"], low=0, high=1)
    return settings


def link_communities(graph, settings: str | None = None, *, linkage: str | None = None,
                     similarity: str | None = None, diagonal: str | None = None, mode: str | None = None,
                     self_loops: bool | None = None, dirweight: float | None = None,
                     combine: str | None = None, ties: str | None = None,
                     progress: bool = False) -> LinkCommunities:
    """Link communities of ``graph`` (anything :func:`topokit.as_graph` accepts).

    Defaults: ``linkage="single"``, ``similarity="tanimoto"``, ``diagonal="mean"``,
    ``mode="directed"``, ``self_loops=False``, ``dirweight=0.5``, ``combine="mean"`` (how the two
    weights of a reciprocal pair combine in ``undirected`` mode), ``ties="finest"`` (the max-D tie
    rule, see :class:`LinkCommunities`). ``settings`` (``"wang2024"``,
    ``"ahn2010"``, ``"linkcomm"``: a named entry of :data:`SETTINGS`) sets several at once; explicit arguments override it. A graph
    whose links fall into separate components is fine: the components join at height 1.
    """
    graph = graph if isinstance(graph, Graph) else as_graph(graph)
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
