"""A trained :class:`snn.SNNPolicy` as a trainable ``torch.nn.Module`` that reproduces its actions.

:class:`SpikingPolicyModule` is one environment step of the policy: the observation normaliser and
input projection (:class:`ObservationEncoder`), ``unfolds`` hybrid Euler steps of the conductance
synapses on the graph's edges (:class:`ConductanceSynapses`, Eq. 5 and :mod:`snn.neurons`), the
spike and reset of each LIF layer (:class:`LIFLayer`, Eq. 6: the input and motor layers by
default) and the motor readout (:class:`MotorReadout`, :mod:`snn.encoding`).

Exactness. With ``exact=True`` every float32 operation of :func:`snn.kernel.advance` is made in the
same order: each target's synaptic sums are accumulated edge by edge in the kernel's order (a
padded in-edge table, one slot after another), the gate is the kernel's Eigen tanh polynomial,
and the input projection is numpy's own float32 einsum (a custom autograd function whose backward
is the linear map's). A spike threshold compares numbers that are bit-identical, so no spike
flips, and actions differ only by the float32 rounding of the last readout (``tanh`` of a small
matrix product): <= 1e-6 over 1,000 HalfCheetah steps for NET-31/46/49 and a ``select``
candidate (tests/snn/test_export_torch.py).

Why not ncps' ``LTCCell`` (Lechner et al. 2020), which integrates the same conductance equation
with the same semi-implicit solver? It cannot reproduce this network to 1e-5: (1) every unit of
an ``LTCCell`` is a graded leaky integrator whose synapses conduct ``sigmoid(sigma (V - mu))``;
ours has LIF neurons that spike and reset inside the unfolds and whose synapses conduct the
spike of the previous unfold (``g = 1`` or 0), and hidden, input and motor neurons form one
recurrent system (edges between any layers), so the LIF layers cannot be wrapped around one
``LTCCell`` call that runs all unfolds with fixed inputs; (2) its inputs act through sigmoid
sensory synapses, ours are a current ``I = P_in x + I0`` on the input neurons; (3) it reads out
the raw potentials of its first ``output_dim`` units, ours the spike rate plus mean potential of
the motor neurons; (4) its float32 arithmetic differs (``torch.sigmoid`` instead of our tanh
form, unordered ``torch.sum`` reductions, ``+ epsilon`` in the denominator), and any rounding
difference flips a spike sooner or later, after which actions differ by O(1).

Training. The spike is a Heaviside step in the forward pass and the fast sigmoid of
Zenke & Ganguli 2018 (SuperSpike) in the backward pass, ``dS/dV = 1 / (1 + k |V - threshold|)^2``
with slope ``k`` (default 10 per unit potential; the threshold is 0.5). The reset is detached
from the surrogate (gradients flow through the spike's transmission, not through the reset).
Synaptic weights, gate slopes and offsets are dense ``(n, n)`` parameters (rows = sources) times a
fixed 0/1 ``mask`` of the graph's edges: a non-edge never enters the computation and gets an
exactly zero gradient, so training never adds a synapse. Weights are not constrained to stay
positive by the module: call :meth:`ConductanceSynapses.apply_weight_constraints` after an
optimiser step (as ncps does).
"""

from __future__ import annotations

import numpy as np
import torch
from torch import nn

from topokit.errors import ConstraintError

from snn import kernel
from snn.export.parts import trained_parts
from snn.policies.spiking import SNNController

F32 = np.float32
_TANH_CLAMP = float(kernel._TANH_CLAMP)
_TANH_P = tuple(torch.tensor(float(c), dtype=torch.float32) for c in kernel._TANH_P)
_TANH_Q = tuple(torch.tensor(float(c), dtype=torch.float32) for c in kernel._TANH_Q)


def eigen_tanh(x: torch.Tensor) -> torch.Tensor:
    """The simulator's float32 tanh (:func:`snn.kernel.tanh`, Eigen's rational approximation), op for op.

    Parameters
    ----------
    x : torch.Tensor
        float32 input.

    Returns
    -------
    torch.Tensor
        ``tanh(x)`` to 3.4e-7, bit-identical to the compiled kernel's.
    """
    a, b = _TANH_P, _TANH_Q
    x = torch.clamp(x, -_TANH_CLAMP, _TANH_CLAMP)
    x2 = x * x
    p = a[6] * x2 + a[5]
    for c in (a[4], a[3], a[2], a[1], a[0]):
        p = p * x2 + c
    q = ((b[3] * x2 + b[2]) * x2 + b[1]) * x2 + b[0]
    return x * p / q


class FastSigmoidSpike(torch.autograd.Function):
    """Heaviside spike ``S = [x >= 0]`` with the fast-sigmoid surrogate gradient ``1 / (1 + k|x|)^2``
    (Zenke & Ganguli 2018)."""

    @staticmethod
    def forward(ctx, x, slope):
        ctx.save_for_backward(x)
        ctx.slope = slope
        return (x >= 0).to(x.dtype)

    @staticmethod
    def backward(ctx, grad):
        (x,) = ctx.saved_tensors
        return grad / (1.0 + ctx.slope * x.abs()) ** 2, None


class _NumpyProjection(torch.autograd.Function):
    """``x @ P.T`` computed by numpy's float32 einsum, as :func:`snn.encoding.input_current` does
    (its SIMD order is not torch's); the backward pass is the linear map's."""

    @staticmethod
    def forward(ctx, projection, x):
        ctx.save_for_backward(projection, x)
        out = np.einsum("io,bo->bi", projection.detach().cpu().numpy(), x.detach().cpu().numpy())
        return torch.from_numpy(out).to(x.device)

    @staticmethod
    def backward(ctx, grad):
        projection, x = ctx.saved_tensors
        return grad.t() @ x, grad @ projection


class ObservationEncoder(nn.Module):
    """Observation -> external current ``(B, n)``: ``x = (o - mean) / std`` in float64, then
    ``I = P_in x + I0`` on the input neurons plus a per-neuron bias (:func:`snn.encoding.input_current`).

    Parameters
    ----------
    obs_mean, obs_std : array_like
        ``(obs_dim,)`` normaliser.
    projection : array_like
        ``(n_input, obs_dim)`` input projection ``P_in``.
    input_neurons : array_like of int
        The input layer's neuron indices.
    n_neurons : int
        Number of neurons n.
    tonic : float
        Constant current ``I0`` on the input neurons.
    neuron_bias : array_like
        ``(n,)`` current per neuron (zeros when the policy does not train one).
    exact : bool
        numpy's einsum for ``P_in x`` (bit-identical to the simulator), else ``x @ P_in.T``.
    """

    def __init__(self, obs_mean, obs_std, projection, input_neurons, n_neurons: int, tonic: float, neuron_bias,
                 exact: bool):
        super().__init__()
        self.register_buffer("obs_mean", _tensor(obs_mean, np.float64))
        self.register_buffer("obs_inv_std", torch.as_tensor(1.0 / np.asarray(obs_std, np.float64)))
        self.projection = nn.Parameter(_tensor(projection, F32))
        self.neuron_bias = nn.Parameter(_tensor(neuron_bias, F32))
        self.register_buffer("input_neurons", _tensor(input_neurons, np.int64))
        self.n_neurons, self.tonic, self.exact = n_neurons, torch.tensor(float(F32(tonic))), exact

    def forward(self, obs: torch.Tensor) -> torch.Tensor:
        """Return the current ``(B, n)`` float32 of raw observations ``(B, obs_dim)``.

        Parameters
        ----------
        obs : torch.Tensor
            Raw observations.

        Returns
        -------
        torch.Tensor
            The external current of every neuron.
        """
        x = ((obs.to(torch.float64) - self.obs_mean) * self.obs_inv_std).to(torch.float32)
        drive = _NumpyProjection.apply(self.projection, x) if self.exact else x @ self.projection.t()
        current = x.new_zeros(x.shape[0], self.n_neurons).index_copy(1, self.input_neurons, drive + self.tonic)
        return current + self.neuron_bias


class LIFLayer(nn.Module):
    """The spike rule of one layer of LIF neurons (Eq. 6): ``S = [V >= threshold]``, then ``V <- reset``
    where it spiked; the spike's gradient is the fast-sigmoid surrogate (module docstring).

    Parameters
    ----------
    neurons : array_like of int
        The layer's neuron indices.
    threshold, reset : array_like
        Per neuron of the layer.
    surrogate_slope : float
        Slope k of the surrogate ``1 / (1 + k |V - threshold|)^2``.
    """

    def __init__(self, neurons, threshold, reset, surrogate_slope: float):
        super().__init__()
        self.register_buffer("neurons", _tensor(neurons, np.int64))
        self.register_buffer("threshold", _tensor(threshold, F32))
        self.register_buffer("reset", _tensor(reset, F32))
        self.surrogate_slope = float(surrogate_slope)

    def forward(self, v: torch.Tensor):
        """Return ``(v after reset, spikes)`` of the layer's potentials ``v`` ``(B, n_layer)``.

        Parameters
        ----------
        v : torch.Tensor
            Potentials after the Euler step.

        Returns
        -------
        tuple of torch.Tensor
            The potentials after the reset and the 0/1 spikes.
        """
        spikes = FastSigmoidSpike.apply(v - self.threshold, self.surrogate_slope)
        fired = spikes.detach()
        return v * (1.0 - fired) + self.reset * fired, spikes


class ConductanceSynapses(nn.Module):
    """One hybrid Euler step of every neuron through the conductance synapses on the graph's edges.

    ``V <- (cm/dt V + gleak vleak + I + sum w g E) / (cm/dt + gleak + sum w g)`` with
    ``g = 1/2 + tanh(sigma/2 (V_pre - mu)) / 2`` from a leaky integrator and ``g`` = its spike of
    the previous unfold from a LIF neuron (:func:`snn.kernel.advance`).

    Parameters
    ----------
    sources, targets : array_like of int
        ``(m,)`` the edges.
    weight, sigma, mu, reversal : array_like
        ``(m,)`` per synapse.
    spiking : array_like of bool
        ``(n,)`` LIF neurons (their synapses transmit spikes).
    cm_dt, gleak, vleak : array_like
        ``(n,)`` per neuron (``cm_dt`` = cm * unfolds).
    exact : bool
        Accumulate each target's sums edge by edge in the kernel's order (else ``index_add``).
    """

    def __init__(self, sources, targets, weight, sigma, mu, reversal, spiking, cm_dt, gleak, vleak, exact: bool):
        super().__init__()
        sources, targets = np.array(sources, np.int64), np.array(targets, np.int64)
        n, m = len(spiking), len(sources)
        dense = lambda values: torch.as_tensor(_dense(n, sources, targets, values))
        self.weight, self.sigma, self.mu = (nn.Parameter(dense(a)) for a in (weight, sigma, mu))
        self.gleak = nn.Parameter(_tensor(gleak, F32))
        self.register_buffer("mask", dense(np.ones(m, F32)))
        self.register_buffer("sources", torch.as_tensor(sources))
        self.register_buffer("targets", torch.as_tensor(targets))
        self.register_buffer("reversal", _tensor(reversal, F32))
        self.register_buffer("spiking_source", _tensor(np.asarray(spiking, bool)[sources], bool))
        self.register_buffer("cm_dt", _tensor(cm_dt, F32))
        self.register_buffer("vleak", _tensor(vleak, F32))
        # in-edges of each target in the kernel's order (stable by edge index), padded with edge m (w = 0)
        order = np.argsort(targets, kind="stable")
        counts = np.bincount(targets, minlength=n)
        slots = np.full((n, max(int(counts.max()), 1)), m, np.int64)
        start = np.r_[0, np.cumsum(counts)]
        for t in range(n):
            slots[t, :counts[t]] = order[start[t]:start[t + 1]]
        slots = np.ascontiguousarray(slots.T)                                         # (K, n)
        reversal_of_slot = np.r_[np.asarray(reversal, F32), F32(0)][slots]
        self.register_buffer("slots", torch.as_tensor(slots[:, None, :].repeat(2, axis=1)))  # (K, 2, n)
        self.register_buffer("slot_factors", torch.as_tensor(np.stack([reversal_of_slot, np.ones_like(reversal_of_slot)], 1)))
        self.exact = exact

    def edge_values(self, matrix: torch.Tensor) -> torch.Tensor:
        """Return the ``(m,)`` entries of a dense ``(n, n)`` matrix (masked) on the graph's edges.

        Parameters
        ----------
        matrix : torch.Tensor
            ``weight``, ``sigma`` or ``mu``.

        Returns
        -------
        torch.Tensor
            One value per edge, in edge order.
        """
        return (matrix * self.mask)[self.sources, self.targets]

    def apply_weight_constraints(self) -> None:
        """Clip the weights, gate slopes and leak conductances at 0 in place (after an optimiser step)."""
        with torch.no_grad():
            for p in (self.weight, self.sigma, self.gleak):
                p.clamp_(min=0.0)

    def edge_parameters(self):
        """Return ``(w, sigma / 2, mu)`` on the edges, each ``(m,)`` (constant over a step's unfolds).

        Returns
        -------
        tuple of torch.Tensor
            Weights, half gate slopes and gate offsets, in edge order.
        """
        w, sigma, mu = (self.edge_values(p) for p in (self.weight, self.sigma, self.mu))
        return w, 0.5 * sigma, mu

    def forward(self, v, fired, drive, edges=None):
        """Return the potentials after one Euler step, before the spike rule.

        Parameters
        ----------
        v : torch.Tensor
            ``(B, n)`` potentials.
        fired : torch.Tensor
            ``(B, n)`` spikes of the previous unfold (0/1).
        drive : torch.Tensor
            ``(B, n)`` ``gleak vleak + I``.
        edges : tuple of torch.Tensor, optional
            :meth:`edge_parameters`, when already computed for this step.

        Returns
        -------
        torch.Tensor
            ``(B, n)`` new potentials.
        """
        w, half_sigma, mu = self.edge_parameters() if edges is None else edges
        v_pre = v[:, self.sources]
        graded = 0.5 + 0.5 * eigen_tanh(half_sigma * (v_pre - mu))
        gate = torch.where(self.spiking_source, fired[:, self.sources], graded)
        wg = w * gate
        num = self.cm_dt * v + drive
        den = self.cm_dt + self.gleak
        if not self.exact:
            num = num.index_add(1, self.targets, wg * self.reversal)
            return num / (den + torch.zeros_like(num).index_add(1, self.targets, wg))
        # (B, K, 2, n): slot k of every target holds (w g E, w g) of its k-th in-edge (x 1 is exact)
        table = torch.cat([wg, wg.new_zeros(wg.shape[0], 1)], dim=1)[:, self.slots] * self.slot_factors
        acc = torch.stack([num, den.expand_as(num)], dim=1)
        for column in table.unbind(1):
            acc.add_(column)          # in place on a fresh tensor: autograd keeps working
        return acc[:, 0] / acc[:, 1]


class MotorReadout(nn.Module):
    """Motor activity -> actions: ``z = spikes / unfolds + mean potential`` of the readout neurons,
    ``u = tanh(P_out (z - m) / s + b)`` (:mod:`snn.encoding`), optionally mapped onto the action box.

    Parameters
    ----------
    neurons : array_like of int
        The readout neurons (the motor layer).
    z_mean, z_scale : array_like
        The calibration ``m`` and ``1 / s`` per readout neuron.
    projection : array_like
        ``(act_dim, n_readout)`` ``P_out``.
    bias : array_like
        ``(act_dim,)`` ``b``.
    action_bounds : tuple of array_like or None
        ``(low, high)`` of the action box, or None for ``u``.
    """

    def __init__(self, neurons, z_mean, z_scale, projection, bias, action_bounds):
        super().__init__()
        self.register_buffer("neurons", _tensor(neurons, np.int64))
        self.register_buffer("z_mean", _tensor(np.reshape(z_mean, -1), F32))
        self.register_buffer("z_scale", _tensor(np.reshape(z_scale, -1), F32))
        self.linear = nn.Linear(len(neurons), len(bias))
        with torch.no_grad():
            self.linear.weight.copy_(_tensor(projection, F32))
            self.linear.bias.copy_(_tensor(bias, F32))
        self.bounds = action_bounds is not None
        if self.bounds:
            low, high = (np.asarray(b, np.float64) for b in action_bounds)
            self.register_buffer("low", torch.as_tensor(low))
            self.register_buffer("half_range", torch.as_tensor(0.5 * (high - low)))

    def forward(self, spikes, v_mean, unfolds: int):
        """Return the actions of the spike counts and mean potentials ``(B, n)`` of one step.

        Parameters
        ----------
        spikes, v_mean : torch.Tensor
            Spike counts and mean potentials over the unfolds.
        unfolds : int
            Euler steps per environment step.

        Returns
        -------
        torch.Tensor
            ``(B, act_dim)``: ``u`` in (-1, 1), or environment actions (float64) with bounds.
        """
        z = spikes[:, self.neurons] / float(unfolds) + v_mean[:, self.neurons]
        u = torch.tanh(self.linear((z - self.z_mean) * self.z_scale))
        if not self.bounds:
            return u
        return self.low + (torch.clamp(u.to(torch.float64), -1.0, 1.0) + 1.0) * self.half_range


class SpikingPolicyModule(nn.Module):
    """One environment step of a spiking policy: ``module(obs, state) -> (action, state)``.

    ``state`` is ``(v, fired)``, the ``(B, n)`` potentials and last-unfold spikes (``None``: every
    neuron at rest, as an episode starts). Build one with :func:`snn.export.to_torch` or
    :meth:`from_policy`; the module docstring says what is exact and how it trains.

    Parameters
    ----------
    encoder : ObservationEncoder
        Observation -> current.
    synapses : ConductanceSynapses
        One Euler step of every neuron.
    lif : dict of {str: LIFLayer}
        The spike rule of each LIF layer (``input``, ``motor``, ...).
    readout : MotorReadout
        Motor activity -> action.
    unfolds : int
        Euler steps per environment step.
    rest : array_like
        ``(n,)`` the initial potentials.
    """

    def __init__(self, encoder, synapses, lif, readout, unfolds: int, rest):
        super().__init__()
        self.encoder, self.synapses, self.readout = encoder, synapses, readout
        self.lif = nn.ModuleDict(lif)
        self.unfolds = int(unfolds)
        self.register_buffer("rest", _tensor(rest, F32))

    @classmethod
    def from_policy(cls, trained, theta=None, obs_mean=None, obs_std=None, *, action_bounds=None, exact=True,
                    surrogate_slope=10.0) -> SpikingPolicyModule:
        """Build the module of a trained policy (the arguments of :func:`snn.export.to_torch`).

        Parameters
        ----------
        trained : object or snn.SNNPolicy
            An object with ``policy``, ``theta``, ``obs_mean``, ``obs_std``, or the policy.
        theta : array_like, optional
            Parameters, when ``trained`` is a policy.
        obs_mean, obs_std : array_like, optional
            Normaliser (default: that of ``trained``, else 0 and 1).
        action_bounds : tuple of array_like, optional
            ``(low, high)`` of the action box.
        exact : bool, default True
            The simulator's arithmetic, op for op.
        surrogate_slope : float, default 10.0
            Slope of the fast-sigmoid surrogate.

        Returns
        -------
        SpikingPolicyModule
            The module, in float32 (the normaliser in float64).

        Raises
        ------
        topokit.errors.ConstraintError
            A policy that is not an :class:`snn.SNNPolicy`, or no ``theta``.
        """
        policy, theta, obs_mean, obs_std = trained_parts(
            trained, theta, obs_mean, obs_std, exporter="to_torch",
            refusal="the linear, MLP and LSTM baselines are plain torch models already")
        if policy.network.synapse != "conductance":
            raise ConstraintError("to_torch rebuilds conductance synapses; this policy has current synapses "
                                  "(snn.policies.LIF_CURRENT): export it with snn.export.to_nir, exact for it")
        ctrl = SNNController(policy, theta[None])      # the simulator's own float32 parameters, bit for bit
        net, one = policy.network, lambda a, default: default if a is None else np.asarray(a)[..., 0]
        encoder = ObservationEncoder(obs_mean, obs_std, ctrl.p_in[..., 0], net.input_neurons, net.n_neurons, ctrl.tonic,
                                     one(ctrl.neuron_bias, np.zeros(net.n_neurons, F32)), exact)
        cm_dt = net.cm * F32(net.unfolds)
        synapses = ConductanceSynapses(net.graph.sources, net.graph.targets, ctrl.w[..., 0], one(ctrl.sigma, net.sigma),
                                       one(ctrl.mu, net.mu), net.reversal, np.isfinite(net.threshold), cm_dt,
                                       one(ctrl.gleak, net.gleak), net.vleak, exact)
        lif = {}
        for layer in ("input", "hidden", "motor"):
            idx = net.graph.layer_indices(layer)
            if len(idx) and np.isfinite(net.threshold[idx]).all():
                lif[layer] = LIFLayer(idx, net.threshold[idx], net.reset[idx], surrogate_slope)
        readout = MotorReadout(policy.readout_neurons, ctrl.z_mean, ctrl.z_scale, ctrl.p_out[..., 0], ctrl.bias[..., 0],
                               action_bounds)
        return cls(encoder, synapses, lif, readout, net.unfolds, net.vleak)

    def initial_state(self, batch: int = 1):
        """Return the state of ``batch`` copies at rest (no spikes).

        Parameters
        ----------
        batch : int, default 1
            Number of copies B.

        Returns
        -------
        tuple of torch.Tensor
            ``(v, fired)``, each ``(B, n)`` float32.
        """
        v = self.rest.expand(batch, -1).clone()
        return v, torch.zeros_like(v)

    def forward(self, obs, state=None):
        """One environment step of B copies.

        Parameters
        ----------
        obs : torch.Tensor
            ``(B, obs_dim)`` or ``(obs_dim,)`` raw observations.
        state : tuple of torch.Tensor, optional
            ``(v, fired)`` of the previous step; default: at rest.

        Returns
        -------
        tuple
            ``(action (B, act_dim), (v, fired))``.
        """
        obs = torch.as_tensor(obs)
        if obs.dim() == 1:
            obs = obs.unsqueeze(0)
        v, fired = self.initial_state(obs.shape[0]) if state is None else state
        drive = self.synapses.gleak * self.synapses.vleak + self.encoder(obs)
        spikes = torch.zeros_like(v)
        v_sum = torch.zeros_like(v)
        edges = self.synapses.edge_parameters()
        for _ in range(self.unfolds):
            v = self.synapses(v, fired, drive, edges)
            fired = torch.zeros_like(v)
            for layer in self.lif.values():
                after, s = layer(v[:, layer.neurons])
                v = v.index_copy(1, layer.neurons, after)
                fired = fired.index_copy(1, layer.neurons, s)
            spikes = spikes + fired
            v_sum = v_sum + v
        return self.readout(spikes, v_sum / float(self.unfolds), self.unfolds), (v, fired)


def _tensor(values, dtype) -> torch.Tensor:
    """A torch copy of ``values`` as numpy ``dtype`` (the graph's arrays are read-only)."""
    return torch.from_numpy(np.array(values, dtype))


def _dense(n: int, sources, targets, values) -> np.ndarray:
    out = np.zeros((n, n), F32)
    out[sources, targets] = np.asarray(values, F32)
    return out
