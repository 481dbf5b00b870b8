"""The 2D layered drawing of Wang et al. 2024, Figure 3A-C.

Input regions are red inverted triangles on the top row, hidden regions blue circles in the middle
rows, motor regions yellow triangles on the bottom row; excitatory edges are drawn blue and
inhibitory edges red. Nodes keep their order within a row, so two drawings of the same preset line up.
"""

from __future__ import annotations

import numpy as np

STYLE = {  # layer -> (marker, face colour)
    "input": ("v", "tab:red"),
    "hidden": ("o", "tab:blue"),
    "motor": ("^", "gold"),
}
EDGE_COLOURS = {1: "tab:blue", -1: "tab:red"}


def layered_positions(layered, hidden_per_row: int = 12, zigzag: float = 0.02) -> np.ndarray:
    """``(n, 2)`` positions: inputs at y = 1, hidden rows between, motor at y = 0 (each row
    alternating by +-``zigzag``); x in [0, 1], nodes in their order within a row."""
    pos = np.zeros((layered.n_nodes, 2))
    hidden = layered.layer_indices("hidden")
    n_rows = max(1, int(np.ceil(len(hidden) / hidden_per_row)))
    rows = [("input", layered.layer_indices("input"), 1.0)]
    for r in range(n_rows):
        rows.append(("hidden", hidden[r::n_rows], 1.0 - (r + 1) / (n_rows + 1)))
    rows.append(("motor", layered.layer_indices("motor"), 0.0))
    for k, (_, idx, y) in enumerate(rows):
        if len(idx) == 0:
            continue
        shift = 0.5 / (len(idx) + 1) if rows[k][0] == "hidden" and k % 2 else 0.0  # stagger hidden rows
        pos[idx, 0] = np.arange(1, len(idx) + 1) / (len(idx) + 1) + shift
        pos[idx, 1] = y + zigzag * np.where(np.arange(len(idx)) % 2, -1.0, 1.0)  # keeps in-row edges visible
    return pos


def draw_layered(layered, ax=None, *, with_labels: bool = True, hidden_per_row: int = 12,
                 edge_alpha: float = 0.25, node_size: float = 60.0, title: str | None = None):
    """Draw a :class:`~topokit.layered.LayeredGraph`; returns the matplotlib Axes.

    Edges are one ``LineCollection`` per sign (labelled ``excitatory`` / ``inhibitory``), nodes one
    scatter per layer (labelled by layer), so a caller or a test can find them by label.
    """

    if ax is None:
        import matplotlib.pyplot as plt

        _, ax = plt.subplots(figsize=(9, 5))
    from matplotlib.collections import LineCollection

    pos = layered_positions(layered, hidden_per_row)
    for sign, label in ((1, "excitatory"), (-1, "inhibitory")):
        k = layered.signs == sign
        segments = np.stack([pos[layered.sources[k]], pos[layered.targets[k]]], axis=1)
        ax.add_collection(LineCollection(segments, colors=EDGE_COLOURS[sign], linewidths=0.6,
                                         alpha=edge_alpha, label=f"{label} ({int(k.sum())})", zorder=1))
    for layer, (marker, colour) in STYLE.items():
        idx = layered.layer_indices(layer)
        ax.scatter(pos[idx, 0], pos[idx, 1], marker=marker, s=node_size, c=colour, edgecolors="black",
                   linewidths=0.5, label=f"{layer} ({len(idx)})", zorder=2)
        if with_labels:
            dy = 0.04 if layer == "input" else -0.05
            for i in idx:
                ax.annotate(layered.nodes[i], pos[i], xytext=(0, 9 if dy > 0 else -11),
                            textcoords="offset points", ha="center", fontsize=6, zorder=3)
    ax.set_xlim(-0.03, 1.03)
    ax.set_ylim(-0.12, 1.12)
    ax.set_axis_off()
    ax.legend(loc="upper left", bbox_to_anchor=(1.0, 1.0), fontsize=7, frameon=False)
    ax.set_title(title if title is not None else repr(layered), fontsize=8)
    return ax
