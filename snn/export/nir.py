"""A trained spiking policy as a NIR graph (Pedersen et al. 2024, Nat Commun 15:8122), and its
fidelity when snnTorch runs that graph.

The graph. Every neuron j of our network follows one semi-implicit Euler step per unfold
(:mod:`snn.neurons`, ``c = cm * unfolds``)::

    V_j <- (c V_j + b_j + sum_i C_ji x_i + I_j) / (c + L_j)                               (1)

with ``x_i`` the spike ``s_i`` (0/1, previous unfold) of a LIF source or the potential ``V_i`` of a
leaky-integrator source, ``I_j`` the observation current. For current synapses between LIF
neurons (:data:`snn.policies.LIF_CURRENT`) this is exact: ``L_j = gleak_j``, ``C_ji = sum w E`` over
the edges i -> j, ``b_j = gleak_j vleak_j`` (+ the neuron bias). A conductance synapse
``w g (E - V_j)`` with ``g = sigmoid(sigma (V_i - mu))`` (Eq. 5) is not linear in (x, V_j), and NIR
has no conductance or sigmoid primitive, so **no exact export of the conductance network exists**:
it is linearised to first order around an operating point (mean potentials ``V*`` and spike
probabilities per unfold ``s*`` of the trained network under standard-normal normalised
observations, seeded), ``w g (E - V_j) ~ w [g* (E - V*_j) + g' (E - V*_j)(x_i - x*_i) - g* (V_j - V*_j)]``
with ``g' = sigma g* (1 - g*)`` (1 for a spiking source): ``L_j = gleak_j + sum w g*``, ``C_ji = sum w g' (E - V*_j)``,
and the constant terms go into ``b_j``. The spike and reset stay exact.

Discretisation. NIR's LIF and LI are continuous, ``tau dv/dt = (v_leak - v) + R I``. Step (1) is
exactly their forward-Euler step ``v <- v + dt/tau (v_leak - v + R I)`` at the simulator's step
``dt`` (one unfold) with ``tau_j = dt (c + L_j) / L_j``, ``R = tau / dt``, ``v_leak = 0`` and the input
``I = (b_j + sum_i C_ji x_i + I_j) / (c + L_j)``: the couplings are NIR ``Linear`` nodes, the
observation current an ``Affine`` on the raw observation (normaliser, input projection, tonic current
and ``b_j`` folded in). ``dt`` defaults to 1e-4 s, the step snnTorch's NIR import assumes; an
exact-exponential integrator at the same ``dt`` would decay by ``exp(-dt/tau)`` instead. NIR spikes
at ``v > v_threshold``, we at ``>=`` (a tie has probability ~0 in float32). The recurrent input is the
previous unfold's spike (or potential), as in our kernel; a simulator that feeds a graded hidden
potential through within the same unfold differs from (1) by that ordering too.

The readout is no NIR primitive (a tanh of an affine map of the motor neurons' spike rate plus
mean potential, :mod:`snn.encoding`); it travels in the graph's ``metadata`` (``readout_*``) with the
neuron index of every NIR neuron (``lif_neurons``, ``hidden_neurons``) and ``unfolds``.
"""

from __future__ import annotations

import math
from dataclasses import asdict, dataclass

import nir
import nirtorch
import numpy as np
import snntorch
import torch
from snntorch.import_nir import _nir_to_snntorch_module

from snn.encoding import decode_actions, motor_activity, to_action_space
from snn.export.parts import trained_parts
from snn.policies.spiking import SNNController, SNNPolicy

F32 = np.float32
SNNTORCH_DT = 1e-4   # the step snntorch.import_nir maps NIR time constants with (hard-coded there)
NIR_HOLDS = ("LIF, CubaLIF, LI, IF and integrator neurons joined by Affine, Linear, Conv and Scale maps; "
             "no tanh MLP, no LSTM gate, no conductance or sigmoid synapse")


def _trained_parts(trained, theta, obs_mean, obs_std):
    return trained_parts(trained, theta, obs_mean, obs_std, exporter="to_nir", refusal=f"NIR holds {NIR_HOLDS}")


def is_exact(policy: SNNPolicy) -> bool:
    """Whether ``policy`` exports to NIR exactly: current synapses and LIF neurons only."""
    return policy.network.synapse == "current" and bool(np.isfinite(policy.network.threshold).all())


def operating_point(policy: SNNPolicy, theta, *, copies: int = 64, steps: int = 40, seed: int = 0):
    """Mean potential ``V*`` and spike probability per unfold ``s*`` of every neuron, ``(n,)`` each,
    over the last half of ``steps`` steps of ``copies`` copies under standard-normal normalised observations."""
    rng = np.random.default_rng(seed)
    ctrl = SNNController(policy, np.repeat(np.asarray(theta, np.float64)[None], copies, 0))
    vs, fired = [], []
    for _ in range(steps):
        ctrl.act(rng.standard_normal((copies, policy.obs_dim)))
        vs.append(ctrl.v)
        fired.append(ctrl.fired)
    return (np.mean(vs[steps // 2:], axis=(0, 2), dtype=np.float64),
            np.mean(fired[steps // 2:], axis=(0, 2), dtype=np.float64))


def linear_form(policy: SNNPolicy, theta, *, seed: int = 0):
    """``(L, C, b, exact)`` of step (1) (module docstring): leak ``L`` (n,), coupling ``C`` (n, n) with
    rows = targets, constant current ``b`` (n,), and whether the form is exact."""
    net, ctrl = policy.network, SNNController(policy, np.asarray(theta, np.float64)[None])
    one = lambda a, default: np.asarray(default if a is None else a[..., 0], np.float64)
    src, tgt = net.graph.sources, net.graph.targets
    w, rev = one(ctrl.w, None), net.reversal.astype(np.float64)
    gleak = one(ctrl.gleak, net.gleak)
    spiking = np.isfinite(net.threshold)
    b = gleak * net.vleak + one(ctrl.neuron_bias, np.zeros(net.n_neurons))
    exact = is_exact(policy)
    if exact:
        leak, coupling = gleak, w * rev
    else:
        v_star, s_star = operating_point(policy, theta, seed=seed)
        sigma, mu = one(ctrl.sigma, net.sigma), one(ctrl.mu, net.mu)
        graded = 1.0 / (1.0 + np.exp(-sigma * (v_star[src] - mu)))
        gate = np.where(spiking[src], s_star[src], graded)
        slope = np.where(spiking[src], 1.0, sigma * graded * (1.0 - graded))
        conductance = net.synapse == "conductance"
        drive = rev - v_star[tgt] if conductance else rev
        x_star = np.where(spiking[src], s_star[src], v_star[src])
        leak = gleak + (np.bincount(tgt, w * gate, net.n_neurons) if conductance else 0.0)
        coupling = w * slope * drive
        constant = w * (gate * drive - slope * drive * x_star + (gate * v_star[tgt] if conductance else 0.0))
        b = b + np.bincount(tgt, constant, net.n_neurons)
    matrix = np.zeros((net.n_neurons, net.n_neurons))
    np.add.at(matrix, (tgt, src), coupling)
    return leak, matrix, b, exact


def to_nir_graph(trained, *, theta=None, obs_mean=None, obs_std=None, dt: float = SNNTORCH_DT,
                 seed: int = 0) -> nir.NIRGraph:
    """The NIR graph of a trained spiking policy (the arguments of :func:`snn.export.to_nir`)."""
    policy, theta, obs_mean, obs_std = _trained_parts(trained, theta, obs_mean, obs_std)
    net, ctrl = policy.network, SNNController(policy, theta[None])
    leak, matrix, b, exact = linear_form(policy, theta, seed=seed)
    c = net.cm.astype(np.float64) * net.unfolds
    scale = 1.0 / (c + leak)
    tau = dt * (c + leak) / leak
    p_in = np.zeros((net.n_neurons, policy.obs_dim))
    p_in[net.input_neurons] = ctrl.p_in[..., 0]
    bias = b.copy()
    bias[net.input_neurons] += ctrl.tonic
    enc_w, enc_b = p_in / obs_std, bias - (p_in / obs_std) @ obs_mean    # I = P_in (o - mean) / std + bias
    spiking = np.isfinite(net.threshold)
    pops = {name: np.flatnonzero(mask) for name, mask in (("lif", spiking), ("hidden", ~spiking))}
    pops = {name: idx for name, idx in pops.items() if len(idx)}
    f32 = lambda a: np.ascontiguousarray(a, F32)
    nodes = {"input": nir.Input(np.array([policy.obs_dim]))}
    edges = []
    for name, idx in pops.items():
        zeros = f32(np.zeros(len(idx)))
        encoder = "encoder" if name == "lif" else "hidden_encoder"
        nodes[encoder] = nir.Affine(f32(enc_w[idx] * scale[idx, None]), f32(enc_b[idx] * scale[idx]))
        if name == "lif":
            nodes[name] = nir.LIF(tau=f32(tau[idx]), r=f32(tau[idx] / dt), v_leak=zeros,
                                  v_threshold=f32(net.threshold[idx]), v_reset=f32(net.reset[idx]))
        else:
            nodes[name] = nir.LI(tau=f32(tau[idx]), r=f32(tau[idx] / dt), v_leak=zeros)
        edges += [("input", encoder), (encoder, name)]
    for source, s_idx in pops.items():
        for target, t_idx in pops.items():
            block = matrix[np.ix_(t_idx, s_idx)] * scale[t_idx, None]
            if block.any():
                nodes[f"{source}_to_{target}"] = nir.Linear(f32(block))
                edges += [(source, f"{source}_to_{target}"), (f"{source}_to_{target}", target)]
    out = "lif" if "lif" in pops else "hidden"
    nodes["output"] = nir.Output(np.array([len(pops[out])]))
    edges.append((out, "output"))
    metadata = {"source": "brain-topokit snn.export.to_nir", "exact": int(exact), "dt": float(dt),
                "unfolds": int(net.unfolds), "lif_neurons": pops.get("lif", np.zeros(0, np.int64)),
                "hidden_neurons": pops.get("hidden", np.zeros(0, np.int64)),
                "readout_neurons": np.asarray(policy.readout_neurons, np.int64),
                "readout_mean": f32(ctrl.z_mean[:, 0]), "readout_scale": f32(ctrl.z_scale[:, 0]),
                "readout_weight": f32(ctrl.p_out[..., 0]), "readout_bias": f32(ctrl.bias[:, 0]),
                "readout": "u = tanh(readout_weight ((z - readout_mean) * readout_scale) + readout_bias), "
                           "z = spike count / unfolds + mean potential over the unfolds of readout_neurons"}
    return nir.NIRGraph(nodes=nodes, edges=edges, metadata=metadata)


class _Potential(torch.nn.Module):
    """NIR ``LI`` as snnTorch's ``Leaky`` without threshold or reset; returns the potential."""

    def __init__(self, node: nir.LI):
        super().__init__()
        beta = torch.as_tensor(1.0 - SNNTORCH_DT / node.tau, dtype=torch.float32)
        self.leaky = snntorch.Leaky(beta=beta, threshold=math.inf, reset_mechanism="none", init_hidden=True)

    @property
    def mem(self):
        return self.leaky.mem

    def forward(self, x):
        self.leaky(x * torch.as_tensor(1.0, dtype=x.dtype))
        return self.leaky.mem


def nir_simulator(graph: nir.NIRGraph) -> torch.nn.Module:
    """snnTorch's network of a NIR graph: ``module(x, state) -> (spikes, state)``, one call per unfold.

    Nodes map through snnTorch's own converter (``snntorch.import_nir``; LIF -> ``snntorch.Leaky``
    with its dt = 1e-4), LI -> ``snntorch.Leaky`` without threshold, and nirtorch's interpreter runs
    the graph, feeding recurrent edges the previous call's output. ``snntorch.import_from_nir`` is
    not used: it routes a recurrent LIF's external input through the recurrent weights.
    """
    convert = lambda node: _nir_to_snntorch_module(node, init_hidden=True)
    node_map = {nir.Affine: convert, nir.Linear: convert, nir.LIF: convert, nir.LI: _Potential}
    return nirtorch.nir_to_torch(graph, node_map)


class NIRSimulation:
    """B copies of a NIR graph of :func:`to_nir_graph` in snnTorch, acting on raw observations.

    Parameters
    ----------
    graph : nir.NIRGraph
        A graph written by :func:`snn.export.to_nir` (its metadata holds the readout).
    batch : int, default 1
        Number of copies B.
    """

    def __init__(self, graph: nir.NIRGraph, batch: int = 1):
        meta = graph.metadata
        self.module, self.state, self.batch = nir_simulator(graph), None, int(batch)
        self.unfolds = int(meta["unfolds"])
        self.pops = {name: np.asarray(meta[f"{key}_neurons"], np.int64)
                     for name, key in (("lif", "lif"), ("hidden", "hidden")) if len(meta[f"{key}_neurons"])}
        self.n = sum(len(idx) for idx in self.pops.values())
        self.readout = np.asarray(meta["readout_neurons"], np.int64)
        self.z_mean, self.z_scale = (np.asarray(meta[k], F32)[:, None] for k in ("readout_mean", "readout_scale"))
        self.p_out = np.asarray(meta["readout_weight"], F32)[..., None]
        self.bias = np.asarray(meta["readout_bias"], F32)[:, None]

    def act(self, obs) -> np.ndarray:
        """``(B, act_dim)`` actions in [-1, 1] of raw observations ``(B, obs_dim)``; the state is kept."""
        x = torch.as_tensor(np.asarray(obs, F32))
        spikes, v_sum = np.zeros((self.n, self.batch), F32), np.zeros((self.n, self.batch), F32)
        with torch.no_grad():
            for _ in range(self.unfolds):
                out, self.state = self.module(x, self.state)
                for name, idx in self.pops.items():
                    v_sum[idx] += getattr(self.module, name).mem.numpy().T
                if "lif" in self.pops:
                    spikes[self.pops["lif"]] += out.numpy().T
        z = (motor_activity(spikes, v_sum / F32(self.unfolds), self.unfolds, self.readout) - self.z_mean) * self.z_scale
        return decode_actions(self.p_out, self.bias, z)


@dataclass(frozen=True)
class NIRFidelity:
    """How the NIR export acts beside our kernel (:func:`snn.export.nir_fidelity`).

    Parameters
    ----------
    task : str
        The task.
    seeds : list of int
        The episodes' reset seeds.
    exact : bool
        Whether the export is exact (:data:`snn.policies.LIF_CURRENT`) or linearised.
    steps : int
        Environment steps compared (all episodes of our kernel's run).
    action_rmse, action_max_abs : float
        RMSE and largest absolute difference of the actions in [-1, 1] of snnTorch running the NIR
        graph on our kernel's observation sequence (open loop).
    reward_kernel, reward_nir : list of float
        Episode rewards with our kernel and with snnTorch acting (closed loop, same seeds).
    reward_difference : float
        Mean of ``reward_nir - reward_kernel``.
    dt : float
        The NIR time step of one unfold.
    """

    task: str
    seeds: list
    exact: bool
    steps: int
    action_rmse: float
    action_max_abs: float
    reward_kernel: list
    reward_nir: list
    reward_difference: float
    dt: float

    def to_dict(self) -> dict:
        """The fields as a JSON-able dict."""
        return asdict(self)


def _episode(task, seed: int, limit: int, actor, shadow=None):
    """One episode driven by ``actor(o) -> u``; returns (reward, per-step |u - shadow(o)| rows)."""
    env = task.make()
    try:
        obs, _ = env.reset(seed=int(seed))
        low, high = env.action_space.low.astype(np.float64), env.action_space.high.astype(np.float64)
        total, diffs = 0.0, []
        for _ in range(limit):
            u = actor(obs)
            if shadow is not None:
                diffs.append(np.abs(np.asarray(shadow(obs), np.float64) - u))
            obs, reward, terminated, truncated, _ = env.step(to_action_space(u, low, high))
            total += float(reward)
            if terminated or truncated:
                break
        return total, diffs
    finally:
        env.close()


def fidelity(trained, episodes: int, *, task=None, seed: int = 0, max_steps=None, dt: float = SNNTORCH_DT,
             path=None) -> NIRFidelity:
    """The body of :func:`snn.export.nir_fidelity` (see there)."""
    from snn.ars import episode_seeds
    from snn.tasks import get_task

    policy, theta, mean, std = _trained_parts(trained, None, None, None)
    task = get_task(task if task is not None else trained.task)
    graph = to_nir_graph(trained, dt=dt, seed=seed)
    if path is not None:
        nir.write(path, graph)
        graph = nir.read(path, type_check=True)
    seeds = episode_seeds(getattr(trained, "seed", seed), 2, 0, episodes)
    limit = int(max_steps or task.max_episode_steps)

    def ours():
        ctrl = policy.controller(theta[None])
        return lambda o: ctrl.act(((o - mean) / std)[None])[0]

    def simulated():
        sim = NIRSimulation(graph)
        return lambda o: sim.act(o[None])[0]

    kernel, nir_rewards, diffs = [], [], []
    for s in seeds:
        reward, d = _episode(task, s, limit, ours(), simulated())
        kernel.append(reward)
        diffs += d
        nir_rewards.append(_episode(task, s, limit, simulated())[0])
    diffs = np.asarray(diffs)
    return NIRFidelity(task.name, [int(s) for s in seeds], bool(graph.metadata["exact"]), len(diffs),
                       float(np.sqrt(np.mean(diffs ** 2))), float(diffs.max()), kernel, nir_rewards,
                       float(np.mean(np.subtract(nir_rewards, kernel))), float(dt))
