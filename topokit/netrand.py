"""NET-Rand: random control topologies for a LayeredGraph (Wang et al. 2024, Section 4.3).

The paper's NET-Rand keeps the nodes of each layer and the number of connections and wires them at
random, 70% excitatory. :func:`net_rand` draws the new wiring from the null models of
:mod:`topokit.nulls` (the same engine as the motif nulls):

- ``erdos_renyi`` (default, the paper's): the off-diagonal edges become m distinct ordered pairs drawn
  uniformly from the n(n-1) off-diagonal ones, G(n, m); the weights are shuffled onto the new edges;
- ``degree``: the switch chain that keeps every node's in- and out-degree (Maslov & Sneppen 2002);
  each node keeps its own out-weights (in random order over its new out-edges);
- ``degree_reciprocal``: also keeps every node's number of reciprocal pairs; weights as ``degree``.

Self-loops stay where they are, with their weights (no model moves them). Weights are never
invented, and signs are drawn afresh by ``sign_rule`` (default per edge, 70% excitatory). Same seed,
same graph.
"""

from __future__ import annotations

import numpy as np

from topokit.errors import InvalidGraphError
from topokit.layered import LayeredGraph, draw_signs
from topokit.nulls import NULL_MODELS, null_batches
from topokit.validation import as_rng


def net_rand(layered: LayeredGraph, *, null_model: str = "erdos_renyi", seed=0, sign_rule: str = "edge",
             excitatory_fraction: float = 0.7, swaps_per_edge: float = 10, accepted_per_edge: float = 5,
             name: str | None = None) -> LayeredGraph:
    """A random LayeredGraph with ``layered``'s nodes, layers and edge count (see the module docstring)."""
    if not isinstance(layered, LayeredGraph):
        raise InvalidGraphError(f"net_rand needs a topokit.LayeredGraph (nodes with input/hidden/motor layers), got "
                                f"{type(layered).__name__}; make one with LayeredGraph.from_graph")
    rng = as_rng(seed)
    n = layered.n_nodes
    loop = layered.sources == layered.targets
    src, dst, w = layered.sources[~loop], layered.targets[~loop], layered.weights[~loop]
    adj = np.zeros((n, n), dtype=bool)
    adj[src, dst] = True
    if len(src) == 0 and null_model in NULL_MODELS:
        null = adj  # only self-loops: nothing to rewire
    else:
        null = next(null_batches(adj, 1, null_model, swaps_per_edge, rng, accepted_per_edge=accepted_per_edge)).adjacency[0]
    new_src, new_dst = np.nonzero(null)
    if null_model == "erdos_renyi":
        new_w = rng.permutation(w)
    else:  # each source keeps its out-weights: its out-degree is kept, so the counts match
        order = np.lexsort((rng.random(len(w)), src))
        new_w = w[order]  # grouped by source, in random order within each source, as new_src (sorted) is
    out_src = np.concatenate([new_src, layered.sources[loop]])
    out_dst = np.concatenate([new_dst, layered.targets[loop]])
    weights = np.concatenate([new_w, layered.weights[loop]])
    signs = draw_signs(out_src, n, sign_rule, excitatory_fraction, rng)
    label = name if name is not None else f"NET-Rand({layered.name or 'graph'}, {null_model})"
    return LayeredGraph(layered.nodes, layered.layers, out_src, out_dst, weights, signs, name=label)
