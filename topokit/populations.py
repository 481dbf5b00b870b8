"""Motor regions as populations: each motor node of a LayeredGraph becomes k neurons.

The paper wires one motor neuron per motor region (Wang et al. 2024, Section 3.4), so NET-46 drives
HalfCheetah's 6 actions through 2 motor neurons: the policy's action is a linear map of a
2-dimensional signal (docs/learner/findings.md). A brain region is a population, not one neuron.
:func:`motor_populations` replaces each motor node ``m`` by ``k`` nodes ``m#1 .. m#k`` and splits
every edge at a motor end over the population, keeping its sign and dividing its weight so that the
total weight between any two regions is unchanged:

- ``u -> m`` (u not motor) becomes ``u -> m#i`` for each i, weight ``w / k``;
- ``m -> v`` (v not motor) becomes ``m#i -> v`` for each i, weight ``w / k``;
- ``m -> m'`` (both motor, self-loops included) becomes ``m#i -> m'#j`` for each i, j, weight ``w / k**2``.

Region-level topology (which regions connect, with which sign and total weight) is kept; only the
number of motor neurons, and so the rank of the readout, grows. ``k = 1`` returns the graph itself.
"""

from __future__ import annotations

from numbers import Integral

import numpy as np

from topokit.layered import LayeredGraph, requires_layered
from topokit.validation import Interval, validate_params


@requires_layered()
@validate_params(k=Interval(Integral, 1))
def motor_populations(layered: LayeredGraph, k: int, *, name: str | None = None) -> LayeredGraph:
    """``layered`` with every motor node replaced by a population of ``k`` nodes (the module docstring).

    Parameters
    ----------
    layered : LayeredGraph
        The network (e.g. NET-46).
    k : int
        Neurons per motor region (>= 1; 1 is the paper's model).
    name : str, optional
        The new graph's name. Default: ``"<name> motor x<k>"``.

    Returns
    -------
    LayeredGraph
        ``n + (k - 1) n_motor`` nodes (a motor node ``m`` becomes ``m#1 .. m#k``, in place);
        every edge split as the module docstring says.

    Examples
    --------
    >>> from topokit import LayeredGraph, motor_populations
    >>> tiny = LayeredGraph(("a", "b", "c"), ("input", "hidden", "motor"), [0, 1, 2], [1, 2, 2],
    ...                     [0.5, 1.0, 0.2], [1, -1, 1], name="tiny")
    >>> big = motor_populations(tiny, 2)
    >>> big
    LayeredGraph('tiny motor x2', 1 input / 1 hidden / 2 motor, 7 edges, 5 exc / 2 inh)
    >>> big.to_frame()[["source", "target", "weight", "sign"]].to_string(index=False)
    'source target  weight  sign\\n     a      b    0.50     1\\n     b    c#1    0.50    -1\\n     b    c#2    0.50    -1\\n   c#1    c#1    0.05     1\\n   c#1    c#2    0.05     1\\n   c#2    c#1    0.05     1\\n   c#2    c#2    0.05     1'
    """
    if k == 1:
        return layered
    motor = np.array([layer == "motor" for layer in layered.layers])
    nodes, layers, members = [], [], []
    for node, layer, is_motor in zip(layered.nodes, layered.layers, motor, strict=True):
        copies = [f"{node}#{i}" for i in range(1, k + 1)] if is_motor else [node]
        members.append(range(len(nodes), len(nodes) + len(copies)))
        nodes += copies
        layers += [layer] * len(copies)
    src, dst, weight, sign = [], [], [], []
    for s, t, w, g in zip(layered.sources, layered.targets, layered.weights, layered.signs, strict=True):
        ends = [(a, b) for a in members[s] for b in members[t]]
        src += [a for a, _ in ends]
        dst += [b for _, b in ends]
        weight += [w / len(ends)] * len(ends)
        sign += [g] * len(ends)
    return LayeredGraph(tuple(nodes), tuple(layers), np.array(src), np.array(dst), np.array(weight), np.array(sign),
                        name=name if name is not None else f"{layered.name} motor x{k}")
