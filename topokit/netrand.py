"""NET-Rand: random control topologies for a LayeredGraph (Wang et al. 2024, Section 4.3).

The paper's NET-Rand keeps the nodes of each layer and the number of connections and wires them at
random, 70% excitatory. :func:`net_rand` does exactly that (``model="uniform"``: m distinct ordered
pairs drawn uniformly from the n(n-1) off-diagonal ones), and offers a degree-preserving control
(``model="degree"``: Maslov-Sneppen double edge swaps ``a->b, c->d`` => ``a->d, c->b`` that keep every
node's in- and out-degree, with no self-loops or repeated edges).

Weights are never invented: the original weights are shuffled onto the new edges (uniform) or travel
with their edge slot (degree). Signs are drawn afresh by the ``sign_rule`` (default per edge, 70%).
Same seed, same graph.
"""

from __future__ import annotations

import numpy as np

from topokit.errors import ConstraintError, UnknownNameError
from topokit.layered import LayeredGraph, draw_signs

NULL_MODELS = ("uniform", "degree")


def net_rand(layered: LayeredGraph, *, model: str = "uniform", seed=None, sign_rule: str = "edge",
             excitatory_fraction: float = 0.7, swaps_per_edge: int = 10, name: str | None = None) -> LayeredGraph:
    """A random LayeredGraph with ``layered``'s nodes, layers and edge count (see module docstring)."""
    if model not in NULL_MODELS:
        raise UnknownNameError("NET-Rand model", model, NULL_MODELS)
    if swaps_per_edge < 0:
        raise ConstraintError(f"swaps_per_edge must be >= 0, got {swaps_per_edge}")
    rng = np.random.default_rng(seed)
    n, m = layered.n_nodes, layered.n_edges
    if model == "uniform":
        if m > n * (n - 1):
            raise ConstraintError(f"{m} edges do not fit in {n} nodes without self-loops (at most {n * (n - 1)})")
        codes = rng.choice(n * (n - 1), size=m, replace=False)  # off-diagonal pairs, row-major
        src = codes // (n - 1)
        dst = codes % (n - 1)
        dst = dst + (dst >= src)  # skip the diagonal cell of each row
        weights = rng.permutation(layered.weights)
    else:
        if np.any(layered.sources == layered.targets):
            raise ConstraintError("the degree-preserving NET-Rand needs a graph without self-loops")
        src, dst = _double_edge_swaps(layered.sources, layered.targets, swaps_per_edge * m, rng)
        weights = layered.weights
    signs = draw_signs(src, n, sign_rule, excitatory_fraction, rng)
    label = name if name is not None else f"NET-Rand({layered.name or 'graph'}, {model})"
    return LayeredGraph(layered.nodes, layered.layers, src, dst, weights, signs, name=label)


def _double_edge_swaps(sources, targets, n_swaps: int, rng) -> tuple[np.ndarray, np.ndarray]:
    """Directed Maslov-Sneppen rewiring: ``n_swaps`` attempted swaps; a swap that would make a
    self-loop or a repeated edge is rejected (the attempt still counts, as in igraph's ``rewire``)."""
    src, dst = np.array(sources, dtype=np.int64), np.array(targets, dtype=np.int64)
    m = len(src)
    if m < 2:
        return src, dst
    present = set(zip(src.tolist(), dst.tolist()))
    picks = rng.integers(0, m, size=(n_swaps, 2))
    for i, j in picks.tolist():
        a, b, c, d = src[i], dst[i], src[j], dst[j]
        if i == j or a == d or c == b or (a, d) in present or (c, b) in present:
            continue
        present.difference_update(((a, b), (c, d)))
        present.update(((a, d), (c, b)))
        dst[i], dst[j] = d, b
    return src, dst
