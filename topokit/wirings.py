"""Wirings of other toolkits as :class:`~topokit.LayeredGraph`: ncps' ``Wiring`` (Lechner et al. 2020),
e.g. ``NCP``, ``AutoNCP`` or ``FullyConnected``, read by its attributes (ncps is never imported here)."""

from __future__ import annotations

import numpy as np

from topokit.errors import ConstraintError, InvalidGraphError
from topokit.layered import LayeredGraph

NCPS_LAYERS = {"motor": "motor", "command": "hidden", "inter": "hidden"}
_ATTRIBUTES = ("units", "adjacency_matrix", "sensory_adjacency_matrix", "input_dim", "output_dim")


def from_ncps(wiring, name: str | None = None) -> LayeredGraph:
    """Turn an ncps ``Wiring`` into a LayeredGraph (sensory -> input, inter and command -> hidden, motor -> motor).

    One node per sensory input (``sensory_<i>``, layer ``input``) and one per unit
    (``neuron_<i>``, ncps' names; layer by ``wiring.get_type_of_neuron(i)``: ``motor`` -> motor,
    ``inter`` and ``command`` -> hidden; a wiring without that method marks its first
    ``output_dim`` units as motor, as ncps' base class does). One edge per non-zero entry of
    ``sensory_adjacency_matrix`` (sensory -> unit) and of ``adjacency_matrix`` (unit -> unit), in
    row-major order, sign = the polarity (+1 excitatory, -1 inhibitory), weight 1. The wiring is
    read by duck typing: ncps need not be importable here.

    Parameters
    ----------
    wiring : ncps.wirings.Wiring
        A built wiring (``wiring.build(input_dim)`` called, or passed to an ncps cell once).
    name : str, optional
        The graph's name; default: the wiring's class name (``"AutoNCP"``).

    Returns
    -------
    LayeredGraph
        ``input_dim`` input nodes, then ``units`` nodes, the motor units in the motor layer.

    Raises
    ------
    topokit.errors.ConstraintError
        An object that is not a wiring, a wiring that is not built (no ``input_dim``) or one
        without motor neurons.
    topokit.errors.InvalidGraphError
        Adjacency matrices of the wrong shape, or a polarity other than -1, 0 or +1.

    References
    ----------
    .. [1] Lechner, M., Hasani, R., Amini, A., Henzinger, T. A., Rus, D. & Grosu, R. (2020). Neural
       circuit policies enabling auditable autonomy. Nat. Mach. Intell. 2, 642-652.

    Examples
    --------
    >>> from types import SimpleNamespace
    >>> import numpy as np
    >>> from topokit import from_ncps
    >>> wiring = SimpleNamespace(units=3, input_dim=2, output_dim=1,                  # what ncps' Wiring holds
    ...                          adjacency_matrix=np.array([[0, 0, 0], [1, 0, 0], [-1, 1, 0]]),
    ...                          sensory_adjacency_matrix=np.array([[0, 1, 0], [0, 0, -1]]))
    >>> graph = from_ncps(wiring, name="tiny-ncp")
    >>> graph
    LayeredGraph('tiny-ncp', 2 input / 2 hidden / 1 motor, 5 edges, 3 exc / 2 inh)
    >>> graph.nodes
    ('sensory_0', 'sensory_1', 'neuron_0', 'neuron_1', 'neuron_2')
    """
    missing = [a for a in _ATTRIBUTES if not hasattr(wiring, a)]
    if missing:
        raise ConstraintError(f"{type(wiring).__name__} is not an ncps wiring: it has no {', '.join(missing)} "
                              "(give an ncps.wirings.Wiring such as AutoNCP(19, 2))")
    kind = type(wiring).__name__
    if wiring.input_dim is None or wiring.sensory_adjacency_matrix is None:
        raise ConstraintError(f"the ncps wiring {kind} is not built, so it has no sensory inputs yet; call "
                              "wiring.build(input_dim) first (the observation size)")
    units, n_in = int(wiring.units), int(wiring.input_dim)
    n_motor = int(wiring.output_dim or 0)
    adjacency = _polarities(wiring.adjacency_matrix, (units, units), "adjacency_matrix")
    sensory = _polarities(wiring.sensory_adjacency_matrix, (n_in, units), "sensory_adjacency_matrix")
    if n_motor < 1:
        raise ConstraintError(f"the ncps wiring {kind} has no motor neurons (output_dim={wiring.output_dim}); a policy "
                              "needs motor neurons to emit actions (build it with an output size, e.g. AutoNCP(19, 2))")
    typed = getattr(wiring, "get_type_of_neuron", None)
    types = [typed(i) if callable(typed) else ("motor" if i < n_motor else "inter") for i in range(units)]
    unknown = sorted(set(types) - set(NCPS_LAYERS))
    if unknown:
        raise ConstraintError(f"the ncps wiring {kind} has neurons of type {unknown[0]!r}; known types are "
                              f"{', '.join(NCPS_LAYERS)}")
    if "motor" not in types:
        raise ConstraintError(f"the ncps wiring {kind} has no motor neurons (output_dim={wiring.output_dim}); a policy "
                              "needs motor neurons to emit actions (build it with an output size, e.g. AutoNCP(19, 2))")
    s_src, s_dst = np.nonzero(sensory)
    u_src, u_dst = np.nonzero(adjacency)
    nodes = tuple(f"sensory_{i}" for i in range(n_in)) + tuple(f"neuron_{i}" for i in range(units))
    layers = ("input",) * n_in + tuple(NCPS_LAYERS[t] for t in types)
    sources = np.r_[s_src, n_in + u_src].astype(np.int64)
    targets = np.r_[n_in + s_dst, n_in + u_dst].astype(np.int64)
    signs = np.r_[sensory[s_src, s_dst], adjacency[u_src, u_dst]].astype(np.int8)
    return LayeredGraph(nodes, layers, sources, targets, np.ones(len(sources)), signs, name=name or kind)


def _polarities(matrix, shape, what: str) -> np.ndarray:
    """``matrix`` as an int array of ``shape`` with entries in {-1, 0, +1}; InvalidGraphError otherwise."""
    a = np.asarray(matrix)
    if a.shape != shape:
        raise InvalidGraphError(f"the wiring's {what} has shape {a.shape}, expected {shape}")
    if not np.isin(a, (-1, 0, 1)).all():
        raise InvalidGraphError(f"the wiring's {what} holds values other than -1, 0 and +1 (the synapse polarities)")
    return a.astype(np.int64)
