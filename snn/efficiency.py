"""Operations and energy per environment step of a policy acting (``snn.measure``, ``snn.layer_macs``).

Counted per layer and per environment step, every one of a spiking network's ``unfolds`` solver steps
being one time step of the network:

- ``spikes``: spikes of the LIF neurons (:attr:`snn.network.Step.spikes`);
- ``synops``: synaptic events, ``sum_j spikes_j * fan_out(j)``: a spike is delivered to each synapse out
  of its neuron, one accumulate each (an event-driven implementation adds the weight, and does
  nothing for a synapse whose neuron did not fire);
- ``macs``: dense multiply-accumulates, one per weight used: a synapse out of a leaky integrator (the
  conductance layer, Eq. 5) conducts a graded ``w g`` in every unfold, so ``unfolds`` MACs per step; the
  observation projection ``P_in`` (``n_input x obs_dim``, layer ``input``) and the readout ``P_out``
  (``act_dim x n_readout``, layer ``motor``) once per step; a weight matrix of an MLP or LSTM once per
  step, ``in x out`` (an LSTM layer ``4 h (in + h)``).

Energy (Horowitz 2014, 45 nm, 32-bit float): an add costs ``E_ADD_PJ = 0.9`` pJ, a multiply
``E_MULT_PJ = 3.7`` pJ; an event is one add and a MAC a multiply and an add, so
``E = 0.9 pJ * synops + 4.6 pJ * macs``. Not counted, for every family alike: biases, nonlinearities
(sigmoid, tanh, the spike rule), the O(neurons) state update per unfold, the observation normaliser,
and memory access (which Horowitz shows costs more than the arithmetic). Our conductance synapse
accumulates into two sums (``sum w g`` and ``sum w g E``); like the dense layers it is counted as one
operation per weight. Counting is opt-in (:func:`measure` plays episodes with a recording network);
training and :func:`snn.play` run without it.

References
----------
.. [1] Horowitz, M. (2014). Computing's energy problem (and what we can do about it). IEEE ISSCC
   Digest of Technical Papers, 10-14. https://doi.org/10.1109/ISSCC.2014.6757323
"""

from __future__ import annotations

from dataclasses import dataclass, field, replace
from numbers import Integral

import numpy as np

from topokit.errors import ConstraintError
from topokit.layered import LAYERS
from topokit.validation import InstanceOf, Interval, validate_params

E_ADD_PJ = 0.9   # 32-bit float add, 45 nm (Horowitz 2014)
E_MULT_PJ = 3.7  # 32-bit float multiply, 45 nm (Horowitz 2014)
E_MAC_PJ = E_ADD_PJ + E_MULT_PJ
#: stable-baselines3's defaults for what a job's ``policy_kwargs`` leave out: ActorCriticPolicy's
#: ``net_arch`` ``pi=[64, 64]`` and RecurrentActorCriticPolicy's ``lstm_hidden_size=256``, ``n_lstm_layers=1``
SB3_DEFAULTS = {"net_arch": {"pi": [64, 64]}, "lstm_hidden_size": 256, "n_lstm_layers": 1}


def energy_nj(synops, macs):
    """Energy in nJ of ``synops`` accumulates and ``macs`` multiply-accumulates: ``(0.9 synops + 4.6 macs) / 1000``.

    Parameters
    ----------
    synops : array_like
        Synaptic events (one 32-bit float add each, 0.9 pJ).
    macs : array_like
        Multiply-accumulates (a multiply and an add each, 3.7 + 0.9 pJ).

    Returns
    -------
    numpy.ndarray or float
        Energy in nJ, Horowitz 2014's 45 nm costs.

    Examples
    --------
    >>> from snn import energy_nj
    >>> round(float(energy_nj(1000, 1000)), 6)   # 0.9 nJ of events + 4.6 nJ of MACs
    5.5
    """
    return (E_ADD_PJ * np.asarray(synops, np.float64) + E_MAC_PJ * np.asarray(macs, np.float64)) / 1000.0


@dataclass(frozen=True)
class Efficiency:
    """Mean operations per environment step of a policy, per layer (frozen).

    Parameters
    ----------
    layers : tuple of str
        Layer names (``input``, ``hidden``, ``motor`` for a spiking network; a baseline's weight
        matrices, e.g. ``hidden``, ``output``).
    spikes : numpy.ndarray
        ``(n_layers,)`` spikes per step.
    synops : numpy.ndarray
        ``(n_layers,)`` synaptic events (spikes x fan-out) per step.
    macs : numpy.ndarray
        ``(n_layers,)`` dense multiply-accumulates per step.
    steps : int, default 0
        Environment steps counted (0: counts that follow from the architecture alone).
    returns : numpy.ndarray, optional
        Rewards of the episodes counted.

    Examples
    --------
    >>> import numpy as np
    >>> from snn import Efficiency
    >>> e = Efficiency(("input", "hidden"), np.array([6.0, 0.0]), np.array([12.0, 0.0]), np.array([4.0, 30.0]))
    >>> e.synops_per_step, e.macs_per_step, round(e.energy_per_step_nj, 4)   # (0.9 * 12 + 4.6 * 34) / 1000
    (12.0, 34.0, 0.1672)
    """

    layers: tuple[str, ...]
    spikes: np.ndarray
    synops: np.ndarray
    macs: np.ndarray
    steps: int = 0
    returns: np.ndarray = field(default_factory=lambda: np.zeros(0))

    @property
    def synops_per_step(self) -> float:
        """Synaptic events per environment step, all layers."""
        return float(np.sum(self.synops))

    @property
    def macs_per_step(self) -> float:
        """Dense multiply-accumulates per environment step, all layers."""
        return float(np.sum(self.macs))

    @property
    def energy_per_step_nj(self) -> float:
        """Energy per environment step in nJ (:func:`energy_nj`)."""
        return float(energy_nj(self.synops_per_step, self.macs_per_step))

    def to_frame(self):
        """Return one row per layer: spikes, synops, macs and energy_nj per step.

        Returns
        -------
        pandas.DataFrame
            Indexed by layer.
        """
        import pandas as pd

        return pd.DataFrame({"spikes": self.spikes, "synops": self.synops, "macs": self.macs,
                             "energy_nj": energy_nj(self.synops, self.macs)}, index=pd.Index(self.layers, name="layer"))

    def to_dict(self) -> dict:
        """Return the JSON-able form (:meth:`from_dict` reads it back).

        Returns
        -------
        dict
            ``layers``, ``spikes``, ``synops``, ``macs``, ``steps``, ``returns``.
        """
        return {"layers": list(self.layers), "spikes": np.asarray(self.spikes).tolist(),
                "synops": np.asarray(self.synops).tolist(), "macs": np.asarray(self.macs).tolist(),
                "steps": int(self.steps), "returns": np.asarray(self.returns).tolist()}

    @classmethod
    def from_dict(cls, data: dict) -> Efficiency:
        """Read what :meth:`to_dict` wrote.

        Parameters
        ----------
        data : dict
            The JSON-able form.

        Returns
        -------
        Efficiency
            The counts.
        """
        arrays = {k: np.asarray(data[k], np.float64) for k in ("spikes", "synops", "macs", "returns")}
        return cls(tuple(data["layers"]), steps=int(data["steps"]), **arrays)


def _spiking_parts(policy):
    """(layer of each neuron, fan-out of each neuron, dense MACs per layer and step) of an SNNPolicy."""
    net = policy.network
    g = net.graph
    layer_of = np.asarray(g.layers)
    fan_out = np.bincount(g.sources, minlength=net.n_neurons)
    graded = ~np.isfinite(net.threshold)   # leaky integrators conduct w g in every unfold
    macs = {layer: int(fan_out[graded & (layer_of == layer)].sum()) * net.unfolds for layer in LAYERS}
    macs["input"] += len(net.input_neurons) * policy.obs_dim
    macs["motor"] += policy.act_dim * len(policy.readout_neurons)
    return layer_of, fan_out, macs


def layer_macs(policy) -> dict[str, int]:
    """Dense multiply-accumulates per environment step, per layer, of an ARS policy (see the module docstring).

    Parameters
    ----------
    policy : Policy
        An :class:`snn.SNNPolicy` (layers ``input``, ``hidden``, ``motor``), or a linear (``output``),
        MLP (``hidden``, ``output``) or LSTM (``lstm``, ``output``) baseline.

    Returns
    -------
    dict of {str: int}
        Layer -> MACs per step: ``sum in x out`` over the weight matrices; for a spiking network,
        every synapse out of a leaky integrator once per unfold plus ``P_in`` and ``P_out``.

    Raises
    ------
    topokit.errors.ConstraintError
        A policy of another kind.

    Examples
    --------
    >>> from snn import layer_macs, make_baseline
    >>> layer_macs(make_baseline("mlp", 17, 6, hidden=10))   # 10 x 17, then 6 x 10
    {'hidden': 170, 'output': 60}
    """
    from snn.policies import LinearPolicy, LSTMPolicy, MLPPolicy, SNNPolicy

    if isinstance(policy, SNNPolicy):
        return _spiking_parts(policy)[2]
    if isinstance(policy, MLPPolicy):
        return {"hidden": policy.hidden * policy.obs_dim, "output": policy.act_dim * policy.hidden}
    if isinstance(policy, LSTMPolicy):
        h = policy.hidden
        return {"lstm": 4 * h * (policy.obs_dim + h), "output": policy.act_dim * h}
    if isinstance(policy, LinearPolicy):
        return {"output": policy.act_dim * policy.obs_dim}
    raise ConstraintError(f"cannot count the operations of a {type(policy).__name__}; give an SNNPolicy or a "
                          "baseline of snn.make_baseline (SB3 networks: snn.sb3_layer_macs)")


@validate_params(obs_dim=Interval(Integral, 1), act_dim=Interval(Integral, 1),
                 policy_config=InstanceOf(dict, "an SB3 job's policy configuration",
                                          example={"kind": "ppo", "options": {}}))
def sb3_layer_macs(policy_config: dict, obs_dim: int, act_dim: int) -> dict[str, int]:
    """Multiply-accumulates per environment step of the acting part of an SB3 PPO / RecurrentPPO network.

    The actor only (the value network does not act): for ``recurrent-ppo`` its LSTM layers
    (``4 h (in + h)`` each), then the ``pi`` layers of ``net_arch`` and the action layer, ``in x out``
    each, from the job's ``policy_kwargs`` with SB3's defaults (:data:`SB3_DEFAULTS`) for what they
    leave out.

    Parameters
    ----------
    policy_config : dict
        ``config["policy"]`` of an SB3 job (:func:`snn.sb3.sb3_config`): ``kind`` and ``options``.
    obs_dim : int
        Observation size.
    act_dim : int
        Action size.

    Returns
    -------
    dict of {str: int}
        Layer (``lstm1``, ..., ``pi1``, ..., ``action``) -> MACs per step.

    Raises
    ------
    topokit.errors.UnknownNameError
        A kind that is not an SB3 baseline.

    Examples
    --------
    >>> from snn import sb3_layer_macs
    >>> kwargs = {"net_arch": {"pi": [256, 256], "vf": [256, 256]}}
    >>> sb3_layer_macs({"kind": "ppo", "options": {"policy_kwargs": kwargs}}, 17, 6)
    {'pi1': 4352, 'pi2': 65536, 'action': 1536}
    """
    from topokit.validation import check_choice

    from snn.sb3 import SB3_BASELINES

    check_choice("SB3 baseline", policy_config.get("kind"), SB3_BASELINES)
    kwargs = {**SB3_DEFAULTS, **policy_config.get("options", {}).get("policy_kwargs", {})}
    arch = kwargs["net_arch"]
    widths = list(arch["pi"] if isinstance(arch, dict) else arch)
    macs, width = {}, obs_dim
    if policy_config["kind"] == "recurrent-ppo":
        h = int(kwargs["lstm_hidden_size"])
        for i in range(int(kwargs["n_lstm_layers"])):
            macs[f"lstm{i + 1}"], width = 4 * h * (width + h), h
    for i, units in enumerate(widths):
        macs[f"pi{i + 1}"], width = width * units, units
    macs["action"] = width * act_dim
    return macs


class _RecordingNetwork:
    """A :class:`snn.Network` that adds up the spikes of every :meth:`step` call (what controllers
    call), per neuron over copies."""

    def __init__(self, network):
        self._network = network
        self.spikes = np.zeros(network.n_neurons)

    def __getattr__(self, name):
        return getattr(self._network, name)

    def step(self, *args, **kwargs):
        step = self._network.step(*args, **kwargs)
        self.spikes += step.spikes.sum(axis=1, dtype=np.float64)
        return step


class _Recorded:
    """A policy whose spiking controllers record their spikes (everything else is the policy's)."""

    def __init__(self, policy):
        from snn.policies import SNNPolicy

        self.policy, self.obs_dim, self.act_dim = policy, policy.obs_dim, policy.act_dim
        self.spiking = isinstance(policy, SNNPolicy)
        self.recorders = []

    def controller(self, params):
        ctrl = self.policy.controller(params)
        if self.spiking:
            ctrl.net = _RecordingNetwork(ctrl.net)
            self.recorders.append(ctrl.net)
        return ctrl


@validate_params(episodes=Interval(Integral, 1), max_steps=Interval(Integral, 1, none_ok=True))
def measure(trained, episodes: int = 1, *, max_steps: int | None = None) -> Efficiency:
    """Count the operations of a trained policy over noise-free evaluation episodes (:func:`snn.play`).

    The episodes are :func:`snn.play`'s (the training evaluation's first seeds, the final parameters and
    normaliser), played in lockstep while a recording network adds up every unfold's spikes. Counts are
    means over all steps of all episodes; for a baseline they follow from the architecture
    (:func:`layer_macs`) and the episodes give only the rewards.

    Parameters
    ----------
    trained : TrainedPolicy
        What :func:`snn.load_policy` returns (or one rebuilt from a job record).
    episodes : int, default 1
        Evaluation episodes to count over.
    max_steps : int, optional
        Episode limit. Default: the evaluation's.

    Returns
    -------
    Efficiency
        Per layer spikes, synaptic events and MACs per step, the steps counted and the episodes' rewards.

    Raises
    ------
    topokit.errors.ConstraintError
        Fewer than one episode, or a policy :func:`layer_macs` cannot count.

    Examples
    --------
    >>> import numpy as np
    >>> from snn import SNNPolicy, TrainedPolicy, measure
    >>> from topokit.examples import small_layered
    >>> policy = SNNPolicy.from_graph(small_layered(), 2, 1, tonic=100.0)   # the inputs fire every unfold
    >>> trained = TrainedPolicy(policy, policy.init_params(seed=0), np.zeros(2), np.ones(2), "MountainCarContinuous-v0")
    >>> counts = measure(trained, max_steps=20)
    >>> counts.to_frame().loc["input", ["spikes", "synops"]].tolist()   # 2 neurons x 6 unfolds, fan-out 1
    [12.0, 12.0]
    >>> int(counts.to_frame().loc["hidden", "macs"])   # 4 synapses out of leaky integrators x 6 unfolds
    24
    """
    from snn.playback import play

    macs = layer_macs(trained.policy)
    recorded = _Recorded(trained.policy)
    played = play(replace(trained, policy=recorded), episodes, max_steps=max_steps)
    steps = int(played.lengths.sum())
    layers = tuple(macs)
    spikes = synops = np.zeros(len(layers))
    if recorded.spiking and steps:
        layer_of, fan_out, _ = _spiking_parts(trained.policy)
        per_neuron = sum(r.spikes for r in recorded.recorders) / steps
        spikes = np.array([per_neuron[layer_of == layer].sum() for layer in layers])
        synops = np.array([(per_neuron * fan_out)[layer_of == layer].sum() for layer in layers])
    return Efficiency(layers, spikes, synops, np.array([float(macs[k]) for k in layers]), steps, played.returns)
