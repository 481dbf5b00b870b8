"""A spiking network wired by a :class:`topokit.LayeredGraph`, simulated in batches of B copies.

One neuron per node, one conductance synapse per edge (Wang et al. 2024, Sections 3.4-3.5).
Hidden neurons are leaky integrators (Eq. 5), input and motor neurons leaky integrate-and-fire
(Eq. 6) by default; the model of each layer is a parameter. Excitatory edges get reversal
potential ``E > 0``, inhibitory ones ``E < 0``. The state of B copies is a ``(n_neurons, B)``
float32 array (batch last); every copy may carry its own synaptic weights ``(n_edges, B)``. A synapse from a leaky integrator conducts through the
Eq. 5 gate of its presynaptic potential; a synapse from a spiking neuron conducts ``g = 1`` in the
unfold after a spike (the spike is what a LIF neuron transmits). One unfold costs
O(neurons + synapses) per copy: the gates (once per neuron when sigma and mu are shared per source,
else per synapse), then each target sums its in-edges in edge order; the loop is compiled
(:mod:`snn.kernel`, which lays the B copies out as flat lanes and the edges as jagged diagonals, so
that it vectorises at any B) and a copy's result does not depend on the batch it runs in.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import NamedTuple

import numpy as np

from topokit.errors import ConstraintError, named
from topokit.layered import LAYERS, LayeredGraph
from topokit.validation import check_choice, check_number

from snn.kernel import advance
from snn.neurons import NEURON_MODELS, NeuronConstants

DEFAULT_MODELS = {"input": "lif", "hidden": "li", "motor": "lif"}
SYNAPSES = ("conductance", "current")  # Eq. 5's w g (E - V_post), or the current w g E of Eq. 6
WEIGHT_NORMS = ("mean", "none")
F32 = np.float32


class Copies(NamedTuple):
    """The per-copy constants of B copies (:meth:`Network.copies`), in the kernel's lanes
    (:mod:`snn.kernel`): ``gleak vleak`` (n, 1 or B, neuron order, for the drive), and per neuron lane
    (n B,) ``cm/dt + gleak``, ``cm/dt``, thresholds and resets; per synapse lane (m B,), slot by slot,
    weights and reversal potentials; the slots' lane bounds; per synapse, the position of its
    presynaptic neuron; the gates' half-slopes and offsets and which gates come from LIF neurons (one gate per neuron lane, or per synapse lane when
    ``per_synapse``)."""

    gleak_vleak: np.ndarray
    leak: np.ndarray
    cm_dt: np.ndarray
    threshold: np.ndarray
    reset: np.ndarray
    w: np.ndarray
    reversal: np.ndarray
    slot_lanes: np.ndarray
    sources: np.ndarray
    gate_spiking: np.ndarray
    half_sigma: np.ndarray
    mu: np.ndarray
    per_synapse: bool


class Step(NamedTuple):
    """One environment step of B copies: final potentials, spike counts over the unfolds, mean
    potentials over the unfolds (all (n, B)) and the spikes of the last unfold (the next ``fired``)."""

    v: np.ndarray
    spikes: np.ndarray
    v_mean: np.ndarray
    fired: np.ndarray


def _contiguous(a, shape) -> np.ndarray:
    """``a`` as a C-contiguous float32 array of ``shape`` (broadcast and copied only when needed)."""
    a = np.asarray(a, F32)
    if a.shape == shape and a.flags.c_contiguous:
        return a
    out = np.empty(shape, F32)
    out[...] = a            # broadcasts; much cheaper than np.broadcast_to on small arrays
    return out


def _slots(targets, n):
    """The kernel's layout of a graph's edges (jagged diagonals): the neurons ordered by in-degree,
    descending (stable), and the edges slot by slot, slot ``k`` holding the ``k``-th in-edge (in edge
    order) of every neuron with more than ``k``, in that neuron order; so each neuron still sums its
    in-edges in edge order, and the neurons a slot reaches are a prefix of the order.

    Returns ``rows`` (n,), the neuron of each position, ``edges`` (m,), the edges slot by slot, and
    ``ptr``, slot ``k`` being ``edges[ptr[k]:ptr[k + 1]]``."""
    in_degree = np.bincount(targets, minlength=n)
    rows = np.argsort(-in_degree, kind="stable")
    by_target = np.argsort(targets, kind="stable")
    rank = np.arange(len(targets)) - np.repeat(np.cumsum(in_degree) - in_degree, in_degree)   # k of each edge of by_target
    position = np.argsort(rows)[targets[by_target]]
    edges = by_target[np.lexsort((position, rank))]
    ptr = np.r_[0, np.cumsum(np.bincount(rank, minlength=in_degree.max(initial=0)))]
    return rows, edges, ptr


@dataclass(frozen=True, eq=False)
class Network:
    """A spiking network: one neuron per node of a LayeredGraph, one conductance synapse per edge.

    Structure and constants only (frozen); the state of B copies is an ``(n_neurons, B)`` float32
    array that :meth:`simulate` advances by one environment step, ``unfolds`` semi-implicit Euler
    steps of ``dt = 1 / unfolds`` (:mod:`snn.neurons`, compiled in :mod:`snn.kernel`). Build one with
    :meth:`from_layered`.

    Parameters
    ----------
    graph : topokit.LayeredGraph
        The topology: neuron ``i`` is node ``i``, synapse ``k`` is edge ``k``.
    models : tuple of str
        Per neuron, ``"li"`` (leaky integrator, Eq. 5) or ``"lif"`` (leaky integrate-and-fire, Eq. 6).
    weights : numpy.ndarray
        ``(m,)`` initial synaptic weights, > 0.
    reversal : numpy.ndarray
        ``(m,)`` reversal potential E of each synapse (> 0 excitatory, < 0 inhibitory).
    sigma : numpy.ndarray
        ``(m,)`` gate slopes.
    mu : numpy.ndarray
        ``(m,)`` gate offsets.
    cm : numpy.ndarray
        ``(n,)`` membrane capacitances.
    gleak : numpy.ndarray
        ``(n,)`` leak conductances.
    vleak : numpy.ndarray
        ``(n,)`` leak potentials.
    threshold : numpy.ndarray
        ``(n,)`` spike thresholds, ``+inf`` for leaky integrators.
    reset : numpy.ndarray
        ``(n,)`` potentials after a spike.
    unfolds : int, default 6
        Euler steps per environment step (>= 1).
    synapse : {'conductance', 'current'}, default 'conductance'
        ``conductance``: synapse k injects ``w_k g_k (E_k - V_post)`` (Eq. 5); ``current``: it
        injects ``w_k g_k E_k``, independent of the postsynaptic potential (Eq. 6's current-based
        LIF input), so ``E_k = +-1`` is the synapse's sign.

    Raises
    ------
    topokit.errors.ConstraintError
        ``unfolds`` that is not a whole number >= 1.
    topokit.errors.UnknownNameError
        An unknown ``synapse``.

    See Also
    --------
    SNNPolicy : The trainable policy around a network.

    References
    ----------
    .. [1] Wang, Y. et al. (2024). Brain topology improved spiking neural network for efficient
       reinforcement learning of continuous control. Front. Neurosci. 18:1325062, Sections
       3.4-3.5, Eq. 5-6. https://doi.org/10.3389/fnins.2024.1325062

    Examples
    --------
    >>> import numpy as np
    >>> from snn import Network
    >>> from topokit.examples import small_layered
    >>> net = Network.from_layered(small_layered())
    >>> net.n_neurons, net.n_synapses, len(net.input_neurons), len(net.motor_neurons)
    (5, 6, 2, 1)
    >>> current = np.zeros((net.n_neurons, 4), np.float32)
    >>> current[net.input_neurons] = 2.0
    >>> step = net.simulate(net.rest(4), current)
    >>> step.v.shape, step.spikes[net.input_neurons].sum(axis=0).tolist()
    ((5, 4), [12.0, 12.0, 12.0, 12.0])
    """

    graph: LayeredGraph
    models: tuple[str, ...]          # per neuron: "li" or "lif"
    weights: np.ndarray              # (m,) initial synaptic weights (> 0)
    reversal: np.ndarray             # (m,) E per synapse
    sigma: np.ndarray                # (m,)
    mu: np.ndarray                   # (m,)
    cm: np.ndarray                   # (n,)
    gleak: np.ndarray                # (n,)
    vleak: np.ndarray                # (n,)
    threshold: np.ndarray            # (n,) +inf for leaky integrators
    reset: np.ndarray                # (n,)
    unfolds: int = 6
    synapse: str = "conductance"
    _rows: np.ndarray = field(init=False, repr=False)        # the kernel's lane blocks: neurons by in-degree, descending
    _slot_edges: np.ndarray = field(init=False, repr=False)  # edges slot by slot (jagged diagonals, :func:`_slots`)
    _slot_ptr: np.ndarray = field(init=False, repr=False)    # slot k is _slot_edges[_slot_ptr[k]:_slot_ptr[k + 1]]
    _spiking: np.ndarray = field(init=False, repr=False)     # (n,) LIF neurons (finite threshold)
    _layers: dict = field(init=False, repr=False)
    _neuron_gate: tuple | None = field(init=False, repr=False)   # (sigma/2, mu) per source, if shared

    def __post_init__(self):
        check_number("unfolds", self.unfolds, low=1, integer=True)
        check_choice("synapse", self.synapse, SYNAPSES)
        object.__setattr__(self, "_spiking", np.isfinite(self.threshold))
        for name, value in zip(("_rows", "_slot_edges", "_slot_ptr"), _slots(self.graph.targets, self.n_neurons)):
            object.__setattr__(self, name, value)
        object.__setattr__(self, "_layers", {layer: self.graph.layer_indices(layer) for layer in LAYERS})
        object.__setattr__(self, "_neuron_gate", self._shared_gates())

    def _shared_gates(self):
        """When every synapse out of a leaky integrator has the same sigma and mu (the default, and after
        :func:`snn.policies.centre_gates`), the gate is a function of the presynaptic neuron alone:
        it is then computed once per neuron, not once per synapse (same arithmetic, same bits)."""
        n = self.graph.n_nodes
        graded = np.flatnonzero(~self._spiking[self.graph.sources])
        src = self.graph.sources[graded]
        half_sigma, mu = np.zeros(n, F32), np.zeros(n, F32)
        half_sigma[src], mu[src] = F32(0.5) * self.sigma[graded], self.mu[graded]
        if np.array_equal(half_sigma[src], F32(0.5) * self.sigma[graded]) and np.array_equal(mu[src], self.mu[graded]):
            return np.ascontiguousarray(half_sigma[:, None]), np.ascontiguousarray(mu[:, None])
        return None

    @classmethod
    def from_layered(cls, graph: LayeredGraph, *, models: dict[str, str] | None = None, unfolds: int = 6,
                     constants: NeuronConstants = NeuronConstants(), weight_norm: str = "mean",
                     synapse: str = "conductance") -> Network:
        """Build the spiking network of a LayeredGraph.

        Excitatory edges get reversal potential ``e_excitatory``, inhibitory ones ``e_inhibitory``;
        every neuron starts with the constants of ``constants``.

        Parameters
        ----------
        graph : topokit.LayeredGraph
            The topology; it needs input and motor nodes and at least one edge.
        models : dict of {str: str}, optional
            Layer (``input``, ``hidden``, ``motor``) -> neuron model (``li`` or ``lif``). Default:
            LIF input and motor neurons, leaky-integrator hidden neurons (the paper's).
        unfolds : int, default 6
            Euler steps per environment step.
        constants : NeuronConstants, default NeuronConstants()
            Neuron and synapse constants.
        weight_norm : {'mean', 'none'}, default 'mean'
            ``mean`` scales the graph's weights (relative strengths kept) so that a neuron's summed
            input weight is 1 on average, comparable to its leak conductance; ``none`` uses them as
            they are.
        synapse : {'conductance', 'current'}, default 'conductance'
            Conductance synapses (Eq. 5) or current synapses (see :class:`Network`).

        Returns
        -------
        Network
            The network.

        Raises
        ------
        topokit.errors.ConstraintError
            A graph without input or motor nodes, or without edges.
        topokit.errors.UnknownNameError
            An unknown layer, neuron model or ``weight_norm``.

        Examples
        --------
        >>> from snn import Network
        >>> from topokit.examples import small_layered
        >>> net = Network.from_layered(small_layered(), models={"hidden": "lif"}, unfolds=3)
        >>> sorted(set(net.models)), net.unfolds
        (['lif'], 3)
        >>> float(Network.from_layered(small_layered()).weights.sum())  # mean normalisation: n_neurons
        5.0
        """
        for layer in ("input", "motor"):
            if not len(graph.layer_indices(layer)):
                raise ConstraintError(f"{named('the graph', graph.name)} has no {layer} nodes; a policy needs input "
                                      "nodes to receive observations and motor nodes to emit actions "
                                      "(give some nodes the layer, e.g. via roles sensory/motor)")
        if graph.n_edges == 0:
            raise ConstraintError(f"{named('the graph', graph.name)} has no edges: nothing connects input to motor nodes")
        models = {**DEFAULT_MODELS, **(models or {})}
        for layer, model in models.items():
            check_choice("layer", layer, LAYERS)
            check_choice("neuron model", model, NEURON_MODELS)
        check_choice("weight normalisation", weight_norm, WEIGHT_NORMS)
        per_neuron = tuple(models[layer] for layer in graph.layers)
        n, m, c = graph.n_nodes, graph.n_edges, constants
        w = graph.weights * (n / graph.weights.sum()) if weight_norm == "mean" else graph.weights
        lif = np.array([mdl == "lif" for mdl in per_neuron])
        return cls(
            graph=graph, models=per_neuron, weights=w.astype(F32),
            reversal=np.where(graph.signs > 0, c.e_excitatory, c.e_inhibitory).astype(F32),
            sigma=np.full(m, c.sigma, F32), mu=np.full(m, c.mu, F32),
            cm=np.full(n, c.cm, F32), gleak=np.full(n, c.gleak, F32), vleak=np.full(n, c.vleak, F32),
            threshold=np.where(lif, c.threshold, np.inf).astype(F32), reset=np.full(n, c.reset, F32),
            unfolds=unfolds, synapse=synapse,
        )

    # -- sizes ----------------------------------------------------------------------------------
    @property
    def n_neurons(self) -> int:
        """Number of neurons n (the graph's nodes)."""
        return self.graph.n_nodes

    @property
    def n_synapses(self) -> int:
        """Number of synapses m (the graph's edges)."""
        return self.graph.n_edges

    @property
    def input_neurons(self) -> np.ndarray:
        """Indices of the input-layer neurons (they receive the observation current)."""
        return self._layers["input"]

    @property
    def motor_neurons(self) -> np.ndarray:
        """Indices of the motor-layer neurons (their activity is decoded into actions)."""
        return self._layers["motor"]

    def rest(self, batch: int) -> np.ndarray:
        """Return the initial state of ``batch`` copies: every neuron at its leak potential.

        Parameters
        ----------
        batch : int
            Number of copies B.

        Returns
        -------
        numpy.ndarray
            ``(n, batch)`` float32 potentials.
        """
        return np.repeat(self.vleak[:, None], batch, axis=1)

    # -- dynamics -------------------------------------------------------------------------------
    def simulate(self, v, current, weights=None, *, fired=None, sigma=None, mu=None, gleak=None) -> Step:
        """Advance B copies by one environment step (:func:`snn.kernel.advance`).

        Each of the ``unfolds`` Euler steps computes the gates, then the semi-implicit update
        ``V <- (cm/dt V + gleak vleak + sum w g E + I) / (cm/dt + gleak + sum w g)`` and the spike
        rule (with ``synapse="current"`` the ``sum w g`` stays out of the denominator). A synapse from a leaky integrator conducts ``g = sigmoid(sigma (V_pre - mu))``
        (Eq. 5); a synapse from a spiking (LIF) neuron conducts ``g = 1`` in the unfold after a
        spike, else 0. A copy's result does not depend on the batch it runs in.

        Parameters
        ----------
        v : array_like
            ``(n, B)`` potentials (not modified).
        current : array_like
            ``(n, B)`` external current I, held over the step (broadcastable, e.g. ``(n, 1)``).
        weights : array_like, optional
            ``(m, B)`` or ``(m, 1)`` synaptic weights. Default: the network's initial weights.
        fired : array_like, optional
            ``(n, B)``, which neurons spiked in the previous unfold (the ``fired`` of the last
            :class:`Step`). Default: none.
        sigma : array_like, optional
            ``(m, B)`` per-copy gate slopes. Default: the network's.
        mu : array_like, optional
            ``(m, B)`` per-copy gate offsets. Default: the network's.
        gleak : array_like, optional
            ``(n, B)`` per-copy leak conductances. Default: the network's.

        Returns
        -------
        Step
            ``v`` the final potentials, ``spikes`` the spike counts over the unfolds, ``v_mean`` the
            mean potentials over the unfolds and ``fired`` the spikes of the last unfold, each
            ``(n, B)``.

        Examples
        --------
        >>> import numpy as np
        >>> from snn import Network
        >>> from topokit.examples import small_layered
        >>> net = Network.from_layered(small_layered())
        >>> step = net.simulate(net.rest(2), np.zeros((net.n_neurons, 1)))
        >>> float(step.spikes.sum()), bool(step.fired.any())   # no input: nothing reaches threshold
        (0.0, False)
        """
        v = np.asarray(v)
        return self.step(self.copies(v.shape[1], weights, sigma=sigma, mu=mu, gleak=gleak), v, current, fired)

    def copies(self, batch: int, weights=None, *, sigma=None, mu=None, gleak=None) -> Copies:
        """Return the constants of B copies that every :meth:`step` of them reuses.

        What :meth:`simulate` would derive from the same arguments on every call, made once:
        a lockstep controller builds it when its batch is made or shrinks, not every step.

        Parameters
        ----------
        batch : int
            Number of copies B.
        weights : array_like, optional
            ``(m, B)`` or ``(m, 1)`` synaptic weights. Default: the network's initial weights.
        sigma : array_like, optional
            ``(m, B)`` per-copy gate slopes. Default: the network's.
        mu : array_like, optional
            ``(m, B)`` per-copy gate offsets. Default: the network's.
        gleak : array_like, optional
            ``(n, B)`` per-copy leak conductances. Default: the network's.

        Returns
        -------
        Copies
            The kernel's per-copy arrays (float32, C-contiguous).
        """
        n, m, rows, edges = self.n_neurons, self.n_synapses, self._rows, self._slot_edges
        per_copy = lambda a, count: _contiguous(a, (count, batch))
        neuron_lanes = lambda a: np.repeat(a[rows], batch) if a.ndim == 1 else per_copy(a, n)[rows].ravel()
        synapse_lanes = lambda a: np.ascontiguousarray(a[edges]).ravel() if a.ndim == 2 else np.repeat(a[edges], batch)
        gleak = self.gleak[:, None] if gleak is None else np.asarray(gleak, F32)
        cm_dt = self.cm * F32(self.unfolds)
        sources = np.argsort(rows)[self.graph.sources[edges]]      # positions of the presynaptic neurons
        spiking = np.flatnonzero(neuron_lanes(self._spiking))
        per_synapse = sigma is not None or mu is not None or self._neuron_gate is None
        if per_synapse:
            half_sigma = synapse_lanes(per_copy(F32(0.5) * (self.sigma[:, None] if sigma is None else np.asarray(sigma, F32)), m))
            mu = synapse_lanes(per_copy(self.mu[:, None] if mu is None else mu, m))
            spiking = np.flatnonzero(synapse_lanes(self._spiking[self.graph.sources]))
        else:
            half_sigma, mu = (neuron_lanes(a[:, 0]) for a in self._neuron_gate)
        return Copies(gleak * self.vleak[:, None], neuron_lanes(per_copy(cm_dt[:, None] + gleak, n)), neuron_lanes(cm_dt),
                      neuron_lanes(self.threshold), neuron_lanes(self.reset),
                      synapse_lanes(per_copy(self.weights[:, None] if weights is None else weights, m)),
                      synapse_lanes(self.reversal), self._slot_ptr * batch, sources.astype(np.uint32), spiking.astype(np.uint32),
                      half_sigma, mu, per_synapse)

    def step(self, copies: Copies, v, current, fired=None) -> Step:
        """Advance B copies by one environment step with their :meth:`copies` constants.

        The same arithmetic as :meth:`simulate`, which is ``step(copies(...), ...)``.

        Parameters
        ----------
        copies : Copies
            What :meth:`copies` returned for these B copies.
        v : array_like
            ``(n, B)`` potentials (not modified).
        current : array_like
            ``(n, B)`` external current I, held over the step (broadcastable, e.g. ``(n, 1)``).
        fired : array_like, optional
            ``(n, B)``, which neurons spiked in the previous unfold. Default: none.

        Returns
        -------
        Step
            As :meth:`simulate`.
        """
        v = np.array(v, dtype=F32, order="C")               # a copy: the kernel advances it in place
        n, batch = v.shape
        drive = _contiguous(copies.gleak_vleak + np.asarray(current, F32), (n, batch))   # gleak vleak + I
        fired = np.zeros((n, batch), bool) if fired is None else np.ascontiguousarray(np.asarray(fired) > 0)
        spikes, v_sum = np.zeros((n, batch), F32), np.zeros((n, batch), F32)
        c = copies
        advance(v, fired, spikes, v_sum, drive, self._rows, c.leak, c.cm_dt, c.threshold, c.reset, c.w, c.reversal,
                c.slot_lanes, c.sources, c.gate_spiking, c.half_sigma, c.mu, c.per_synapse, self.unfolds,
                self.synapse == "conductance")
        return Step(v, spikes, v_sum / F32(self.unfolds), fired)

    def dense_weights(self, weights=None) -> np.ndarray:
        """Return the weight matrix of one copy, rows = sources.

        Parameters
        ----------
        weights : array_like, optional
            ``(m,)`` synaptic weights of one copy. Default: the network's initial weights.

        Returns
        -------
        numpy.ndarray
            ``(n, n)``, ``out[i, j]`` the weight of synapse i -> j, zero wherever the graph has no
            edge.

        Examples
        --------
        >>> from snn import Network
        >>> from topokit.examples import small_layered
        >>> matrix = Network.from_layered(small_layered()).dense_weights()
        >>> matrix.shape, int((matrix > 0).sum())
        ((5, 5), 6)
        """
        w = self.weights if weights is None else np.asarray(weights)
        out = np.zeros((self.n_neurons, self.n_neurons), dtype=w.dtype)
        out[self.graph.sources, self.graph.targets] = w
        return out
