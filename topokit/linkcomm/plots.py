"""Figure 2 of Wang et al. 2024: the link dendrogram with D(h), the participation matrix of regions x
clusters, and community connectedness against cluster size. Each panel draws on the ``ax`` it is
given (or a new one) and returns its Axes; :func:`figure2`, the three panels together, is the one
multi-panel exception and returns its Figure."""

from __future__ import annotations

import numpy as np


def _axes(ax):
    if ax is not None:
        return ax
    import matplotlib.pyplot as plt

    return plt.subplots(figsize=(7, 4))[1]


FULL_TREE_LINKS = 20_000  # larger dendrograms are drawn as their top TRUNCATED_LEAVES clusters


def plot_dendrogram(lc, height: float | None = None, ax=None, density_ax=None, truncated_leaves: int = 2000):
    """The link dendrogram (scipy), the cut height as a dashed line and D(h) on a twin axis."""
    import sys

    from scipy.cluster.hierarchy import dendrogram

    ax = _axes(ax)
    cut = lc.best_height if height is None else float(height)
    big = lc.n_links > FULL_TREE_LINKS
    limit = sys.getrecursionlimit()
    sys.setrecursionlimit(max(limit, 3 * min(lc.n_links, FULL_TREE_LINKS) + 1000))  # scipy recurses per level
    try:
        with np.errstate(all="ignore"):
            dendrogram(lc.dendrogram, ax=ax, no_labels=True, color_threshold=cut, above_threshold_color="0.6",
                       truncate_mode="lastp" if big else None, p=truncated_leaves)
    finally:
        sys.setrecursionlimit(limit)
    ax.axhline(cut, color="red", ls="--", lw=1)
    ax.set_ylabel("height (1 - similarity)")
    ax.set_xlabel(f"{lc.n_links} links" + (f" (top {truncated_leaves} clusters)" if big else ""))
    heights, dens = lc.levels
    dax = density_ax if density_ax is not None else ax.twiny()
    dax.step(np.r_[0.0, dens], np.r_[heights[0], heights], where="post", color="tab:blue", lw=1.5)
    dax.set_xlabel("partition density D", color="tab:blue")
    dax.axhline(cut, color="red", ls="--", lw=1)
    ax.set_title(f"cut at h = {cut:.3g}: D = {lc.density_at(cut):.3f}", fontsize=9)
    return ax


def plot_participation(part, ax=None, min_links: int = 2, max_labels: int = 80, max_clusters: int = 500,
                       max_nodes: int = 2000):
    """Nodes x clusters: which regions each link community touches (the largest ``max_clusters``
    clusters of >= min_links links, the ``max_nodes`` nodes in most of them)."""
    ax = _axes(ax)
    keep = part.nontrivial(min_links)[:max_clusters]
    mat = part.membership(keep)
    if mat.shape[0] > max_nodes:
        busiest = np.argsort(-np.diff(mat.tocsr().indptr), kind="stable")[:max_nodes]
        mat = mat.tocsr()[np.sort(busiest)]
    rows = np.flatnonzero(np.diff(mat.tocsr().indptr))
    ax.imshow(mat[rows].toarray(), aspect="auto", interpolation="nearest", cmap="Greys")
    ax.set_xlabel(f"link community ({len(keep)} with >= {min_links} links)")
    ax.set_ylabel(f"node ({len(rows)} of {part.graph.n_nodes})")
    if len(rows) <= max_labels and mat.shape[0] == part.graph.n_nodes:
        ax.set_yticks(range(len(rows)), [part.graph.nodes[i] for i in rows], fontsize=5)
    return ax


def plot_connectedness(part, ax=None, min_links: int = 2):
    """Community connectedness (Eq. 4) against the number of nodes of each community."""
    ax = _axes(ax)
    keep = part.nontrivial(min_links)
    ax.scatter(part.node_counts[keep], part.connectedness()[keep], s=12, alpha=0.7)
    ax.set_xlabel("nodes in community")
    ax.set_ylabel("community connectedness C")
    return ax


def figure2(lc, height: float | None = None, min_links: int = 2):
    """All three panels side by side, cut at ``height`` (None: the max-D cut); returns the Figure."""
    import matplotlib.pyplot as plt

    part = lc.cut(height)
    fig, axes = plt.subplots(1, 3, figsize=(15, 4.5), gridspec_kw={"width_ratios": [1.4, 1, 1]})
    plot_dendrogram(lc, part.height, ax=axes[0])
    plot_participation(part, ax=axes[1], min_links=min_links)
    plot_connectedness(part, ax=axes[2], min_links=min_links)
    fig.tight_layout()
    return fig
