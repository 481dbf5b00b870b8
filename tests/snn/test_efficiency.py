"""Operation counts (snn.efficiency) against a hand count on a tiny graph, a naive per-unfold recount
through Network.step, the weight shapes of the baselines and the SB3 actors' own modules."""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest

from topokit.errors import ConstraintError
from topokit.layered import LayeredGraph

from snn import LSTMPolicy, MLPPolicy, Network, SNNPolicy, TrainedPolicy, layer_macs, make_baseline, measure, play
from snn.efficiency import E_ADD_PJ, E_MULT_PJ, Efficiency, energy_nj, sb3_layer_macs

TASK = "MountainCarContinuous-v0"  # 2 observations, 1 action, no MuJoCo: cheap episodes


def four_nodes() -> LayeredGraph:
    """i -> h1, i -> h2, h1 -> h2, h1 -> m, h2 -> m, m -> h1 (input i, hidden h1 h2, motor m)."""
    return LayeredGraph(("i", "h1", "h2", "m"), ("input", "hidden", "hidden", "motor"),
                        [0, 0, 1, 1, 2, 3], [1, 2, 2, 3, 3, 1], [1.0, 1.0, 0.5, 2.0, 1.0, 1.0], [1, 1, -1, 1, 1, 1],
                        name="four")


def trained(policy, seed=0, steps=25) -> TrainedPolicy:
    theta = policy.init_params(seed=seed)
    return TrainedPolicy(policy, theta, np.zeros(2), np.ones(2), TASK, config={"protocol": {"max_episode_steps": steps}})


def test_hand_count_on_a_tiny_graph():
    """A tonic current of 100 makes the input neuron fire in every unfold (its potential after a reset,
    100 / (cm unfolds + gleak) = 25, is far above the threshold 0.5): typed by hand from the graph."""
    unfolds = 6
    policy = SNNPolicy.from_graph(four_nodes(), 2, 1, tonic=100.0, unfolds=unfolds)
    counts = measure(trained(policy), max_steps=25).to_frame()
    assert counts.loc["input", "spikes"] == 6.0             # 1 neuron x 6 unfolds
    assert counts.loc["input", "synops"] == 12.0            # fan-out 2 (i -> h1, i -> h2)
    assert counts.loc["hidden", "spikes"] == 0.0 and counts.loc["hidden", "synops"] == 0.0   # leaky integrators
    assert counts.loc["hidden", "macs"] == 3 * 6            # h1 -> h2, h1 -> m, h2 -> m, every unfold
    assert counts.loc["input", "macs"] == 1 * 2             # P_in: 1 input neuron x 2 observations
    assert counts.loc["motor", "macs"] == 1 * 1             # P_out: 1 action x 1 motor neuron
    assert counts.loc["motor", "synops"] == counts.loc["motor", "spikes"] * 1   # m -> h1


def naive_counts(policy, trained_policy, episodes, monkeypatch):
    """Spikes and events per layer and step, recounted unfold by unfold: every Network.step call of a
    plain snn.play is repeated as ``unfolds`` one-unfold steps of the same network (cm scaled so that
    cm/dt, hence every per-copy constant, is the same), and each unfold's spikes are delivered along the
    graph's edges with numpy."""
    net = policy.network
    g = net.graph
    one = dataclasses.replace(net, cm=net.cm * np.float32(net.unfolds), unfolds=1)
    original = Network.step
    spikes, events, steps = np.zeros(g.n_nodes), np.zeros(g.n_nodes), [0]

    def recount(self, copies, v, current, fired=None):
        step = original(self, copies, v, current, fired)
        for _ in range(net.unfolds):
            v, _, _, fired = original(one, copies, v, current, fired)
            spikes[:] += fired.sum(axis=1)
            np.add.at(events, g.sources, fired[g.sources].sum(axis=1))   # one event per edge out of a spike
        np.testing.assert_array_equal(v, step.v)
        steps[0] += v.shape[1]
        return step

    monkeypatch.setattr(Network, "step", recount)
    played = play(trained_policy, episodes)
    monkeypatch.undo()
    layers = np.array(g.layers)
    per_layer = lambda a: {layer: a[layers == layer].sum() / steps[0] for layer in ("input", "hidden", "motor")}
    return per_layer(spikes), per_layer(events), steps[0], played


def test_counts_match_a_naive_recount_unfold_by_unfold(monkeypatch):
    five = LayeredGraph(("i", "j", "h1", "h2", "m"), ("input", "input", "hidden", "hidden", "motor"),
                        [0, 1, 0, 2, 2, 3, 4], [2, 3, 3, 3, 4, 4, 2], [8.0, 8.0, 4.0, 3.0, 8.0, 8.0, 2.0],
                        [1, 1, 1, -1, 1, 1, -1], name="five")   # strong synapses: every layer fires
    policy = SNNPolicy.from_graph(five, 2, 1, models={"hidden": "lif"}, weight_norm="none")
    theta = policy.init_params(seed=0)
    policy.unpack(theta)["output"][:] = 3.0   # the car moves: observations, hence spike rates, vary
    tp = dataclasses.replace(trained(policy, steps=60), theta=theta)
    spikes, events, steps, played = naive_counts(policy, tp, 2, monkeypatch)
    counts = measure(tp, 2)
    frame = counts.to_frame()
    assert counts.steps == steps == played.lengths.sum() == 120
    assert min(spikes.values()) > 0 and played.returns[0] != played.returns[1]   # every layer fires
    for layer in ("input", "hidden", "motor"):
        assert frame.loc[layer, "spikes"] == pytest.approx(spikes[layer], rel=1e-12)
        assert frame.loc[layer, "synops"] == pytest.approx(events[layer], rel=1e-12)
    assert frame.loc["hidden", "macs"] == 0     # no leaky integrator left: nothing dense but P_in and P_out
    np.testing.assert_array_equal(counts.returns, played.returns)   # counting does not change the episodes


def test_counting_is_opt_in():
    policy = SNNPolicy.from_graph(four_nodes(), 2, 1)
    measure(trained(policy), max_steps=5)
    assert type(policy.network) is Network and type(policy.controller(policy.init_params(0)).net) is Network


def test_mlp_and_lstm_macs_are_sum_in_times_out():
    mlp = make_baseline("mlp", 17, 6, hidden=10)
    assert isinstance(mlp, MLPPolicy) and layer_macs(mlp) == {"hidden": 10 * 17, "output": 6 * 10}
    lstm = make_baseline("lstm", 17, 6, hidden=9)
    assert isinstance(lstm, LSTMPolicy) and layer_macs(lstm) == {"lstm": 4 * 9 * 17 + 4 * 9 * 9, "output": 6 * 9}
    for policy in (mlp, lstm, make_baseline("linear", 17, 6)):  # every weight matrix (2-D block) once per step
        weights = sum(np.prod(shape) for _, shape in policy.layout.blocks if len(shape) == 2)
        assert sum(layer_macs(policy).values()) == weights
    counts = measure(trained(make_baseline("mlp", 2, 1, hidden=5)), max_steps=10)
    assert counts.macs_per_step == 5 * 2 + 1 * 5 and counts.synops_per_step == 0.0 and counts.steps == 10


def test_energy_uses_horowitz_2014():
    assert (E_ADD_PJ, E_MULT_PJ) == (0.9, 3.7)   # 45 nm, 32-bit float add / multiply (ISSCC 2014, Figure 1.1.9)
    e = Efficiency(("a", "b"), np.array([1.0, 0.0]), np.array([100.0, 0.0]), np.array([10.0, 1000.0]))
    assert e.energy_per_step_nj == pytest.approx((100 * 0.9 + 1010 * (0.9 + 3.7)) / 1000)
    assert energy_nj(0, 1) == pytest.approx(0.0046)
    back = Efficiency.from_dict(e.to_dict())
    assert back.layers == e.layers and back.energy_per_step_nj == e.energy_per_step_nj


def test_sb3_macs_count_the_actor_modules():
    """Against the networks SB3 builds: the weights of the actor's LSTM, pi layers and action layer."""
    pytest.importorskip("sb3_contrib")
    import gymnasium as gym
    import torch

    from snn.sb3 import build_model, sb3_options
    from snn.tasks import get_task

    task = get_task("HalfCheetah-v4")
    env = gym.make("Pendulum-v1")     # the shapes are what matters: build on a small box, count for its sizes
    obs_dim, act_dim = env.observation_space.shape[0], env.action_space.shape[0]
    for kind in ("ppo", "recurrent-ppo"):
        options = {k: v for k, v in sb3_options(kind, task).items() if k != "normalize"}
        policy = build_model(kind, env, 0, options).policy
        modules = [*policy.mlp_extractor.policy_net, policy.action_net]
        weights = sum(m.weight.numel() for m in modules if isinstance(m, torch.nn.Linear))
        if kind == "recurrent-ppo":
            weights += sum(p.numel() for name, p in policy.lstm_actor.named_parameters() if name.startswith("weight"))
        config = {"kind": kind, "options": sb3_options(kind, task)}
        assert sum(sb3_layer_macs(config, obs_dim, act_dim).values()) == weights
    defaults = sb3_layer_macs({"kind": "recurrent-ppo", "options": {}}, 3, 1)   # SB3's defaults: LSTM 256, pi 64-64
    assert defaults == {"lstm1": 4 * 256 * (3 + 256), "pi1": 256 * 64, "pi2": 64 * 64, "action": 64}


def test_bad_input():
    with pytest.raises(ConstraintError, match="episodes must be"):
        measure(trained(make_baseline("linear", 2, 1)), 0)
    with pytest.raises(ConstraintError, match="cannot count the operations of a str"):
        layer_macs("mlp")
    with pytest.raises(Exception, match="unknown SB3 baseline"):
        sb3_layer_macs({"kind": "mlp"}, 2, 1)
