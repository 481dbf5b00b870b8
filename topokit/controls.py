"""Control topologies for ablations: what is left of a LayeredGraph when one part of its structure is
destroyed (issue 12's "can the topology matter at all?").

- :func:`shuffle_weights` keeps the edge set and each edge's sign, and permutes the weights over the
  edges (the weighted-network null that keeps the binary topology; e.g. Rubinov & Sporns 2011);
- :func:`dense_like` replaces the wiring by a complete directed graph (every ordered pair of distinct
  nodes) with the reference's input and motor counts and as many hidden nodes as keep the number of
  synapses closest to the reference's: a "dense hidden layer of the same parameter count".

The degree-preserving and uniform random rewirings are :func:`topokit.net_rand` (``null_model=``).
Weights are never invented: they are drawn from the reference's own weights. Same seed, same graph.
"""

from __future__ import annotations

import numpy as np

from topokit.layered import LayeredGraph, draw_signs, requires_layered
from topokit.netrand import SIGN_PARAMETERS
from topokit.validation import seeded, validate_params


@requires_layered(with_edges=True)
@seeded
def shuffle_weights(layered: LayeredGraph, *, seed=0, name: str | None = None) -> LayeredGraph:
    """``layered`` with its weights permuted uniformly at random over its edges.

    Parameters
    ----------
    layered : LayeredGraph
        The reference topology; nodes, layers, edges and signs are kept.
    seed : int or numpy.random.Generator, default 0
        Seed of the permutation.
    name : str, optional
        Name of the result (default ``"<name> (weights shuffled)"``).

    Returns
    -------
    LayeredGraph
        The same edge set and signs; ``weights`` is a permutation of ``layered.weights``.

    Raises
    ------
    InvalidGraphError
        If ``layered`` is not a LayeredGraph or has no edges.

    Examples
    --------
    >>> import numpy as np
    >>> from topokit import LayeredGraph
    >>> from topokit.controls import shuffle_weights
    >>> g = LayeredGraph(("a", "b", "c"), ("input", "hidden", "motor"), [0, 1, 0], [1, 2, 2], [1.0, 2.0, 3.0], [1, 1, -1])
    >>> s = shuffle_weights(g, seed=1)
    >>> s.sources.tolist(), s.targets.tolist(), s.signs.tolist(), sorted(s.weights.tolist())
    ([0, 1, 0], [1, 2, 2], [1, 1, -1], [1.0, 2.0, 3.0])
    """
    weights = seed.permutation(layered.weights)
    label = name if name is not None else f"{layered.name or 'graph'} (weights shuffled)"
    return LayeredGraph(layered.nodes, layered.layers, layered.sources, layered.targets, weights, layered.signs,
                        name=label)


@requires_layered(with_edges=True)
@seeded
@validate_params(**SIGN_PARAMETERS)
def dense_like(layered: LayeredGraph, *, seed=0, sign_rule: str = "edge", excitatory_fraction: float = 0.7,
               name: str | None = None) -> LayeredGraph:
    """A complete directed graph with ``layered``'s input and motor counts and its synapse count.

    With ``i`` input and ``o`` motor nodes, ``h`` hidden nodes are chosen so that the number of
    synapses ``n (n - 1)``, ``n = i + h + o``, is closest to ``layered.n_edges`` (ties: the smaller
    ``h``). Every ordered pair of distinct nodes is an edge, so the input and output projections of an
    SNN on it are as large as on ``layered`` and its total parameter count nearly the same. Weights
    are a random sample, without replacement where there are enough, of ``layered``'s weights;
    signs are drawn afresh by ``sign_rule`` (see :func:`topokit.layered.draw_signs`).

    Parameters
    ----------
    layered : LayeredGraph
        The reference topology (its input/motor counts, edge count and weights are used).
    seed : int or numpy.random.Generator, default 0
        Seed of the weight sample and the signs.
    sign_rule : {"edge", "dale"}, default "edge"
        How signs are drawn (per edge, or per source neuron).
    excitatory_fraction : float, default 0.7
        Fraction of excitatory edges (or neurons), in [0, 1].
    name : str, optional
        Name of the result (default ``"dense-<n>"``).

    Returns
    -------
    LayeredGraph
        Nodes ``in0..``, ``h0..``, ``out0..`` with layers input, hidden, motor; ``n (n - 1)`` edges.

    Raises
    ------
    InvalidGraphError
        If ``layered`` is not a LayeredGraph or has no edges.

    Examples
    --------
    >>> import numpy as np
    >>> from topokit import LayeredGraph
    >>> from topokit.controls import dense_like
    >>> ring = np.arange(21)
    >>> g = LayeredGraph(tuple(f"v{k}" for k in range(21)), ("input",) * 2 + ("hidden",) * 18 + ("motor",),
    ...                  ring, (ring + 1) % 21, np.ones(21), np.ones(21))
    >>> d = dense_like(g)
    >>> d.n_nodes, d.n_edges, d.layers
    (5, 20, ('input', 'input', 'hidden', 'hidden', 'motor'))
    """
    rng = seed
    n_input, n_motor = layered.layers.count("input"), layered.layers.count("motor")
    fixed = n_input + n_motor
    target = layered.n_edges
    sizes = np.arange(max(fixed, 2), max(fixed, 2) + int(np.sqrt(target)) + 3)
    n = int(sizes[np.argmin(np.abs(sizes * (sizes - 1) - target))])
    n_hidden = n - fixed
    nodes = tuple([f"in{k}" for k in range(n_input)] + [f"h{k}" for k in range(n_hidden)]
                  + [f"out{k}" for k in range(n_motor)])
    layers = ("input",) * n_input + ("hidden",) * n_hidden + ("motor",) * n_motor
    sources, targets = np.nonzero(~np.eye(n, dtype=bool))
    m = len(sources)
    weights = rng.choice(layered.weights, size=m, replace=m > layered.n_edges)
    signs = draw_signs(sources, n, sign_rule, excitatory_fraction, rng)
    return LayeredGraph(nodes, layers, sources, targets, weights, signs, name=name if name is not None else f"dense-{n}")
