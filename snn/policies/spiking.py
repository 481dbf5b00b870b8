"""The spiking network of a LayeredGraph as a policy, with its seeded operating-point calibration
(:func:`centre_gates`, :func:`calibrate_readout`)."""

from __future__ import annotations

import hashlib
import math

import numpy as np

from topokit.errors import UnknownNameError
from topokit.layered import LayeredGraph

from snn.encoding import decode_actions, input_current, motor_activity
from snn.network import Network
from snn.neurons import NeuronConstants
from snn.policies.base import F32, Controller, Layout, Policy, check_sizes

SNN_OPTIONAL = ("leak", "sigma", "mu", "bias")
READOUTS = ("motor", "all")
# The NIR-exact family: every neuron LIF (Eq. 6, ``cm dV/dt = gleak (vleak - V) + sum_k w_k E_k s_k + I``)
# with current synapses; ``SNNPolicy.from_graph(graph, obs_dim, act_dim, **LIF_CURRENT)``. It is a linear
# recurrent network of LIF neurons, which NIR holds exactly (:func:`snn.export.to_nir`).
LIF_CURRENT = {"models": {"input": "lif", "hidden": "lif", "motor": "lif"}, "synapse": "current"}


class SNNPolicy(Policy):
    """The spiking network of a LayeredGraph as a policy (Wang et al. 2024, Sections 3.4-3.5).

    Observations enter as a current ``I = P_in x + I0`` on the input neurons, the network runs one
    environment step (:meth:`snn.Network.simulate`), and the motor neurons' activity ``z`` (spike
    rate plus mean potential, :mod:`snn.encoding`) is decoded as ``u = tanh(P_out (z - m) / s + b)``.
    Trainable parameters: the log weight ratios of the graph's edges (``w = w_graph * exp(theta)``:
    weights stay positive and no edge is ever added or removed), ``P_in``, ``P_out``, the output
    bias ``b`` and, with ``train``, log leak conductances, log gate slopes, gate offsets and neuron
    biases. With ``calibrate=True`` two fixed, seeded initialisations are made once from 256
    initial policies under random observations: every Eq. 5 gate is centred on its presynaptic
    neuron's mean potential, and ``m``, ``s`` are the motor activities' mean and std.

    Parameters
    ----------
    network : Network
        The spiking network.
    obs_dim : int
        Observation size (>= 1).
    act_dim : int
        Action size (>= 1).
    train : tuple of str, default ()
        Optional trainable blocks, any of ``leak`` (log leak conductance per neuron), ``sigma`` (log
        gate slope per synapse), ``mu`` (gate offset per synapse) and ``bias`` (a current per neuron).
    input_scale : float, default 1.0
        Std of the initial input projection is ``input_scale / sqrt(obs_dim)``.
    output_gain : float, default 1.0
        Fixed factor on the output projection.
    tonic : float, default 1.0
        Constant current I0 on the input neurons.
    calibrate : bool, default True
        Centre the gates and calibrate the readout (see above); without it signals fade within two
        synapses and ARS sees almost no gradient.
    readout : {'motor', 'all'}, default 'motor'
        Decode the motor neurons only (the paper's) or every neuron.

    Raises
    ------
    topokit.errors.UnknownNameError
        An unknown ``train`` block or ``readout``.
    topokit.errors.ConstraintError
        ``obs_dim`` or ``act_dim`` below 1.

    See Also
    --------
    make_baseline : The ARS baselines (linear, MLP, LSTM).

    References
    ----------
    .. [1] Wang, Y. et al. (2024). Brain topology improved spiking neural network for efficient
       reinforcement learning of continuous control. Front. Neurosci. 18:1325062.
       https://doi.org/10.3389/fnins.2024.1325062

    Examples
    --------
    >>> import numpy as np
    >>> from snn import SNNPolicy, get_task
    >>> from topokit.examples import small_layered
    >>> policy = SNNPolicy.from_graph(small_layered(), *get_task("MountainCarContinuous-v0").spaces())
    >>> policy.n_params, [name for name, _ in policy.layout.blocks]
    (12, ['log_weight', 'input', 'output', 'bias'])
    >>> theta = policy.init_params(seed=0)
    >>> controller = policy.controller(np.stack([theta, theta, theta]))
    >>> controller.act(np.zeros((3, 2))).shape   # 3 copies, 1 action each
    (3, 1)
    """

    def __init__(self, network: Network, obs_dim: int, act_dim: int, *, train: tuple[str, ...] = (),
                 input_scale: float = 1.0, output_gain: float = 1.0, tonic: float = 1.0,
                 calibrate: bool = True, readout: str = "motor"):
        check_sizes(obs_dim, act_dim)
        if readout not in READOUTS:
            raise UnknownNameError("SNN readout", readout, READOUTS)
        unknown = sorted(set(train) - set(SNN_OPTIONAL))
        if unknown:
            raise UnknownNameError("trainable SNN parameter", unknown[0], SNN_OPTIONAL)
        self.network, self.obs_dim, self.act_dim = network, obs_dim, act_dim
        self.train, self.input_scale = tuple(t for t in SNN_OPTIONAL if t in train), float(input_scale)
        self.output_gain, self.tonic = float(output_gain), float(tonic)
        n, m = network.n_neurons, network.n_synapses
        self.readout = readout
        self.readout_neurons = network.motor_neurons if readout == "motor" else np.arange(n)
        n_in, n_read = len(network.input_neurons), len(self.readout_neurons)
        blocks = [("log_weight", (m,)), ("input", (n_in, obs_dim)), ("output", (act_dim, n_read)), ("bias", (act_dim,))]
        blocks += [b for b in (("log_gleak", (n,)), ("log_sigma", (m,)), ("mu", (m,)), ("neuron_bias", (n,)))
                   if {"log_gleak": "leak", "log_sigma": "sigma", "mu": "mu", "neuron_bias": "bias"}[b[0]] in self.train]
        self.layout = Layout(tuple(blocks))
        self.readout_mean, self.readout_std = 0.0, 1.0
        if calibrate:
            self.network = centre_gates(self)
            self.readout_mean, self.readout_std = calibrate_readout(self)

    @classmethod
    def from_graph(cls, graph: LayeredGraph, obs_dim: int, act_dim: int, *, models=None, unfolds: int = 6,
                   weight_norm: str = "mean", train=(), input_scale: float = 1.0,
                   output_gain: float = 1.0, tonic: float = 1.0, calibrate: bool = True,
                   constants: NeuronConstants = NeuronConstants(), readout: str = "motor",
                   synapse: str = "conductance") -> SNNPolicy:
        """Build the spiking network of a LayeredGraph (:meth:`Network.from_layered`) and its policy.

        Parameters
        ----------
        graph : topokit.LayeredGraph
            The topology (input and motor nodes and at least one edge).
        obs_dim : int
            Observation size.
        act_dim : int
            Action size.
        models : dict of {str: str}, optional
            Layer -> neuron model (``li`` or ``lif``), as :meth:`Network.from_layered`.
        unfolds : int, default 6
            Euler steps per environment step.
        weight_norm : {'mean', 'none'}, default 'mean'
            Normalisation of the graph's weights, as :meth:`Network.from_layered`.
        train : tuple of str, default ()
            Optional trainable blocks (``leak``, ``sigma``, ``mu``, ``bias``).
        input_scale : float, default 1.0
            Scale of the initial input projection.
        output_gain : float, default 1.0
            Fixed factor on the output projection.
        tonic : float, default 1.0
            Constant current on the input neurons.
        calibrate : bool, default True
            Centre the gates and calibrate the readout.
        constants : NeuronConstants, default NeuronConstants()
            Neuron and synapse constants.
        readout : {'motor', 'all'}, default 'motor'
            Which neurons are decoded into actions.
        synapse : {'conductance', 'current'}, default 'conductance'
            Conductance (Eq. 5) or current synapses, as :class:`Network`; :data:`LIF_CURRENT` gives
            current synapses between LIF neurons only (the family :func:`snn.export.to_nir` exports exactly).

        Returns
        -------
        SNNPolicy
            The policy.

        Examples
        --------
        >>> from snn import SNNPolicy
        >>> from topokit.examples import small_layered
        >>> policy = SNNPolicy.from_graph(small_layered(), 2, 1, train=("leak", "sigma"), calibrate=False)
        >>> policy.n_params   # 6 weights + 4 input + 1 output + 1 bias + 5 leaks + 6 slopes
        23
        """
        net = Network.from_layered(graph, models=models, unfolds=unfolds, weight_norm=weight_norm, constants=constants,
                                   synapse=synapse)
        return cls(net, obs_dim, act_dim, train=train, input_scale=input_scale, output_gain=output_gain, tonic=tonic,
                   calibrate=calibrate, readout=readout)

    def init_params(self, seed=None) -> np.ndarray:
        """Return the initial parameters: the graph's weights, a random input projection, zero output.

        Log weight ratios, output projection, bias and the optional blocks are 0 (so the synapses
        start at the graph's weights); the input projection is ``N(0, input_scale^2 / obs_dim)``.

        Parameters
        ----------
        seed : int or numpy.random.Generator, optional
            Seed of the input projection.

        Returns
        -------
        numpy.ndarray
            ``(P,)`` float64.
        """
        rng = np.random.default_rng(seed)
        p = {name: np.zeros(shape) for name, shape in self.layout.blocks}
        p["input"] = rng.standard_normal(p["input"].shape) * (self.input_scale / math.sqrt(self.obs_dim))
        return self.layout.pack(p)

    def synapse_weights(self, params) -> np.ndarray:
        """Return the effective synaptic weights ``w = w_graph * exp(theta)`` of parameter vectors.

        Parameters
        ----------
        params : array_like
            ``(..., P)`` parameter vectors.

        Returns
        -------
        numpy.ndarray
            ``(..., m)`` weights, one per edge of the graph, all > 0.
        """
        return self.network.weights * np.exp(self.unpack(params)["log_weight"])

    def controller(self, params) -> SNNController:
        """Build B copies of the spiking network, one per parameter vector, acting in lockstep.

        Parameters
        ----------
        params : array_like
            ``(B, P)`` parameter vectors, or one ``(P,)`` vector (B = 1).

        Returns
        -------
        Controller
            B copies acting in lockstep: ``act(x)`` maps ``(B, obs_dim)`` normalised observations
            to ``(B, act_dim)`` actions in [-1, 1] (the potentials and last spikes are kept per copy);
            ``keep(rows)`` keeps only those copies.

        Raises
        ------
        topokit.errors.ConstraintError
            Parameters whose last axis is not :attr:`n_params` long.
        """
        return SNNController(self, self._batch(params))

    def config(self) -> dict:
        """Return the JSON-able description of this policy (it enters a training job's cache hash).

        Returns
        -------
        dict
            ``kind`` (``"snn"``), the graph's name and a SHA-256 over its structure and the network's
            constants, ``unfolds``, ``synapse`` (when not ``conductance``), ``train``, ``input_scale``, ``output_gain``, ``tonic``, the
            readout calibration, ``obs_dim`` and ``act_dim``.
        """
        net, g = self.network, self.network.graph
        digest = hashlib.sha256()
        for arr in (g.sources, g.targets, g.weights, g.signs, net.weights, net.reversal, net.sigma, net.mu,
                    net.cm, net.gleak, net.vleak, net.threshold, net.reset):
            digest.update(np.ascontiguousarray(arr).tobytes())
        digest.update(repr((g.nodes, g.layers, net.models)).encode())
        return {"kind": "snn", "graph": g.name, "graph_sha256": digest.hexdigest(), "unfolds": net.unfolds,
                "train": list(self.train), "input_scale": self.input_scale, "output_gain": self.output_gain, "tonic": self.tonic,
                **({"readout_neurons": self.readout} if self.readout != "motor" else {}),
                **({"synapse": net.synapse} if net.synapse != "conductance" else {}),
                "readout": np.round(np.r_[self.readout_mean, self.readout_std], 6).tolist(), "obs_dim": self.obs_dim,
                "act_dim": self.act_dim}


class SNNController(Controller):
    """B copies of an :class:`SNNPolicy` in lockstep; the kernel's per-copy constants
    (:meth:`snn.Network.copies`) are made when the batch is built or shrinks, not every step."""

    def __init__(self, policy: SNNPolicy, params: np.ndarray, calibrated: bool = True):
        self.net = net = policy.network
        p = policy.unpack(params)
        col = lambda a: np.ascontiguousarray(np.moveaxis(a, 0, -1), dtype=F32)  # batch last
        self.w = col(net.weights * np.exp(p["log_weight"]))
        self.p_in, self.p_out, self.bias = col(p["input"]), col(p["output"] * policy.output_gain), col(p["bias"])
        self.gleak = col(net.gleak * np.exp(p["log_gleak"])) if "log_gleak" in p else None
        self.sigma = col(net.sigma * np.exp(p["log_sigma"])) if "log_sigma" in p else None
        self.mu = col(net.mu + p["mu"]) if "mu" in p else None
        self.tonic = policy.tonic
        self.neuron_bias = col(p["neuron_bias"]) if "neuron_bias" in p else None
        self.readout_neurons = policy.readout_neurons
        self.v = net.rest(params.shape[0])
        self.fired = np.zeros_like(self.v, bool)
        mean, std = (policy.readout_mean, policy.readout_std) if calibrated else (0.0, 1.0)
        self.z_mean = np.asarray(mean, F32).reshape(-1, 1)
        self.z_scale = np.asarray(1.0 / np.asarray(std), F32).reshape(-1, 1)
        self._copies = self._kernel_copies()

    def _kernel_copies(self):
        return self.net.copies(self.v.shape[1], self.w, sigma=self.sigma, mu=self.mu, gleak=self.gleak)

    def motor(self, x):
        """Calibrated motor activity ``(z - z_mean) / z_std`` of the copies, ``(n_motor, B)``."""
        net = self.net
        current = input_current(self.p_in, x, net.n_neurons, net.input_neurons, self.tonic)
        if self.neuron_bias is not None:
            current += self.neuron_bias
        self.v, spikes, v_mean, self.fired = net.step(self._copies, self.v, current, self.fired)
        return (motor_activity(spikes, v_mean, net.unfolds, self.readout_neurons) - self.z_mean) * self.z_scale

    def act(self, x):
        return decode_actions(self.p_out, self.bias, self.motor(x))

    def keep(self, rows):
        for name in ("w", "p_in", "p_out", "bias", "gleak", "sigma", "mu", "neuron_bias", "v", "fired"):  # batch-last arrays
            arr = getattr(self, name)
            if arr is not None:
                setattr(self, name, np.ascontiguousarray(arr[..., rows]))
        self._copies = self._kernel_copies()


def _probe(policy: SNNPolicy, copies: int = 256, steps: int = 20, seed: int = 0):
    """Run ``copies`` initial policies (init seeds drawn from ``seed``) on standard-normal observations
    that change every step; returns the motor activities ``(n_motor, .)`` and the potentials
    ``(n, .)`` of the last half of the steps, all copies side by side."""
    rng = np.random.default_rng(seed)
    params = np.stack([policy.init_params(rng.integers(2**32)) for _ in range(copies)])
    ctrl = SNNController(policy, params, calibrated=False)
    zs, vs = [], []
    for _ in range(steps):
        zs.append(ctrl.motor(rng.standard_normal((copies, policy.obs_dim))))
        vs.append(ctrl.v)
    return np.concatenate(zs[steps // 2:], axis=1).astype(np.float64), np.concatenate(vs[steps // 2:], axis=1)


def centre_gates(policy: SNNPolicy) -> Network:
    """Operating-point initialisation: every Eq. 5 gate from a leaky integrator gets ``mu`` = the
    mean potential of its presynaptic neuron under random observations (seeded), so gates start at
    their steepest point (g = 1/2) instead of being shut or saturated."""
    import dataclasses

    _, v = _probe(policy)
    mean_v = v.mean(axis=1).astype(F32)
    return dataclasses.replace(policy.network, mu=mean_v[policy.network.graph.sources])


def calibrate_readout(policy: SNNPolicy):
    """Mean and std of each motor neuron's activity ``z`` under the initial parameters and random
    observations. The controller decodes ``(z - mean) / std``: a fixed, seeded affine rescaling that
    makes one unit of output projection move the action by about one motor-activity std."""
    z, _ = _probe(policy)
    std = z.std(axis=1)
    return z.mean(axis=1), np.where(std < 1e-6, 1.0, std)
