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

from numbers import Real

import numpy as np

from topokit.layered import SIGN_RULES, LayeredGraph, draw_signs, requires_layered
from topokit.nulls import NULL_MODELS, NULL_PARAMETERS, null_batches
from topokit.validation import Interval, Options, seeded, validate_params

#: What ``sign_rule`` and ``excitatory_fraction`` may be wherever signs are drawn.
SIGN_PARAMETERS = dict(sign_rule=Options(SIGN_RULES, "sign rule"), excitatory_fraction=Interval(Real, 0, 1))


@requires_layered()
@seeded
@validate_params(**NULL_PARAMETERS, **SIGN_PARAMETERS)
def net_rand(layered: LayeredGraph, *, null_model: str = "erdos_renyi", seed=0, sign_rule: str = "edge",
             excitatory_fraction: float = 0.7, swaps_per_edge: float = 10, accepted_per_edge: float = 5,
             name: str | None = None) -> LayeredGraph:
    """A random LayeredGraph with ``layered``'s nodes, layers and edge count (see the module docstring).

    The paper's NET-Rand control (Wang et al. 2024 [1]_, Section 4.3): the nodes of each layer and
    the number of connections are kept and the off-diagonal edges rewired by a null model of
    :mod:`topokit.nulls`; weights are the original ones, moved (never invented); signs are drawn
    afresh. ``erdos_renyi`` shuffles the weights over the new edges; the degree models (Maslov &
    Sneppen [2]_) keep every in- and out-degree and each node's own out-weights. Self-loops stay
    where they are.

    Parameters
    ----------
    layered : LayeredGraph
        The network to randomise (e.g. NET-46).
    null_model : {"erdos_renyi", "degree", "degree_reciprocal"}, default "erdos_renyi"
        How the edges are rewired (the paper's: G(n, m)).
    seed : int or numpy.random.Generator, default 0
        A whole number >= 0 (same seed, same graph) or a :class:`numpy.random.Generator`.
    sign_rule : {"edge", "dale"}, default "edge"
        How signs are drawn (:meth:`LayeredGraph.from_graph`).
    excitatory_fraction : float, default 0.7
        The share of excitatory edges or neurons, in [0, 1].
    swaps_per_edge : float, default 10
        Degree models: the least switches proposed per edge.
    accepted_per_edge : float, default 5
        Degree models: the accepted switches per edge the chain must reach.
    name : str, optional
        The new network's label; default ``"NET-Rand(<name>, <null_model>)"``.

    Returns
    -------
    LayeredGraph
        The random network: same nodes, layers, edge count and multiset of weights.

    Raises
    ------
    InvalidGraphError
        If ``layered`` is not a :class:`LayeredGraph`.
    ConstraintError
        If the graph cannot be rewired (complete, or a degree sequence with no switch), or a
        number is out of range.
    UnknownNameError
        If ``null_model`` or ``sign_rule`` is unknown.

    References
    ----------
    .. [1] Wang, Y. et al. (2024). Brain topology improved spiking neural network for efficient
       reinforcement learning of continuous control. Front. Neurosci. 18:1325062.
    .. [2] Maslov, S. & Sneppen, K. (2002). Specificity and stability in topology of protein
       networks. Science 296, 910-913.

    Examples
    --------
    >>> import topokit
    >>> g = topokit.from_numpy([[0, 1, 1, 0], [0, 0, 1, 1], [1, 0, 0, 1], [0, 0, 0, 0]], nodes=tuple("abcd"))
    >>> net = topokit.LayeredGraph.from_graph(g.with_roles(["sensory", "memory", "other", "motor"]), name="toy")
    >>> rand = topokit.net_rand(net, seed=0)
    >>> rand
    LayeredGraph('NET-Rand(toy, erdos_renyi)', 1 input / 2 hidden / 1 motor, 6 edges, 4 exc / 2 inh)
    >>> rand.layers == net.layers, sorted(rand.weights) == sorted(net.weights)
    (True, True)
    >>> topokit.net_rand(net, null_model="degree", seed=0).sources  # out-degrees 2, 2, 2, 0 kept
    array([0, 0, 1, 1, 2, 2])
    """
    rng = seed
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
