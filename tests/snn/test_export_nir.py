"""snn.export.to_nir / nir_fidelity (issue 33, part 3): the NIR file reads back field for field; the
LIF-hidden family (snn.policies.LIF_CURRENT) acts in snnTorch as in our kernel to 1e-4; the graph's
numbers are the hand-derived forward-Euler map; the conductance network's linearisation is first-order
exact at its operating point; baselines and a missing extra are refused with our error."""

from __future__ import annotations

import importlib.util

import numpy as np
import pytest

pytest.importorskip("nir", reason="needs nir (the export extra: pip install 'brain-topokit[export]')")
pytest.importorskip("snntorch", reason="needs snnTorch (the export extra)")
pytest.importorskip("gymnasium", reason="needs gymnasium")

import nir  # noqa: E402

from topokit.errors import ConstraintError  # noqa: E402
from topokit.examples import small_layered  # noqa: E402

from atlas import presets  # noqa: E402
from snn import MLPPolicy, SNNPolicy, TrainedPolicy, get_task  # noqa: E402
from snn.export import nir_fidelity, to_nir  # noqa: E402
from snn.export.nir import linear_form, operating_point  # noqa: E402
from snn.policies import LIF_CURRENT  # noqa: E402

TASK = "HalfCheetah-v4"


def _trained(opts, graph=None, task=TASK, scale=0.3):
    policy = SNNPolicy.from_graph(graph or presets.net46(), *get_task(task).spaces(), **opts)
    theta = policy.init_params(0) + scale * np.random.default_rng(1).standard_normal(policy.n_params)
    obs_dim = policy.obs_dim
    return TrainedPolicy(policy, theta, np.linspace(-0.2, 0.2, obs_dim), np.linspace(0.5, 2.0, obs_dim), task, seed=0)


def _fields(node):
    return {k: v for k, v in node.to_dict().items() if k not in ("type", "input_type", "output_type")}


@pytest.mark.parametrize("opts", [LIF_CURRENT, {}], ids=["lif-current", "conductance"])
def test_write_read_round_trip_is_array_equal(opts, tmp_path):
    trained = _trained(opts)
    graph = to_nir(trained, tmp_path / "policy.nir")
    back = nir.read(tmp_path / "policy.nir", type_check=True)
    assert sorted(back.nodes) == sorted(graph.nodes) and sorted(back.edges) == sorted(graph.edges)
    for name, node in graph.nodes.items():
        assert type(back.nodes[name]) is type(node)
        ours, theirs = _fields(node), _fields(back.nodes[name])
        assert sorted(ours) == sorted(theirs)
        for key, value in ours.items():
            assert np.array_equal(np.asarray(theirs[key]), np.asarray(value)), (name, key)
            assert np.asarray(theirs[key]).dtype == np.asarray(value).dtype, (name, key)
    assert sorted(back.metadata) == sorted(graph.metadata)
    for key, value in graph.metadata.items():
        read = back.metadata[key]
        read = read.decode() if isinstance(read, bytes) else read
        assert np.array_equal(np.asarray(read), np.asarray(value)), key


def test_lif_hidden_family_is_exact_in_snntorch(tmp_path):
    """Independent reference: snnTorch (through nirtorch) runs the written file; our kernel runs the policy."""
    trained = _trained(LIF_CURRENT)
    report = nir_fidelity(trained, episodes=1, max_steps=300, path=tmp_path / "policy.nir")
    assert report.exact and report.steps == 300
    assert report.action_max_abs <= 1e-4
    ctrl = trained.policy.controller(trained.theta[None])         # the comparison is not of constant actions
    actions = np.array([ctrl.act(np.random.default_rng(i).standard_normal((1, 17)))[0] for i in range(50)])
    assert actions.std(axis=0).min() > 0.02


def test_graph_numbers_are_the_forward_euler_map_by_hand():
    policy = SNNPolicy.from_graph(small_layered(), 2, 1, **LIF_CURRENT)
    theta = policy.init_params(0)
    mean, std = np.array([0.5, -1.0]), np.array([2.0, 4.0])
    graph = to_nir(policy, theta=theta, obs_mean=mean, obs_std=std, dt=1e-3)
    net, p = policy.network, policy.unpack(theta)
    # c = cm unfolds = 0.5 * 6 = 3, gleak = 1: tau = dt (c + gleak) / gleak = 4 dt, R = tau / dt = 4
    np.testing.assert_allclose(graph.nodes["lif"].tau, 4e-3, rtol=1e-6)
    np.testing.assert_allclose(graph.nodes["lif"].r, 4.0, rtol=1e-6)
    w = net.weights * np.exp(p["log_weight"])
    expected = np.zeros((5, 5))
    for k, (i, j) in enumerate(zip(net.graph.sources, net.graph.targets)):
        expected[j, i] += w[k] * net.reversal[k] / 4.0                # w E / (c + gleak)
    np.testing.assert_allclose(graph.nodes["lif_to_lif"].weight, expected, rtol=1e-6)
    inputs = net.input_neurons
    enc = graph.nodes["encoder"]
    np.testing.assert_allclose(enc.weight[inputs], p["input"] / std / 4.0, rtol=1e-6)
    np.testing.assert_allclose(enc.bias[inputs], (1.0 - (p["input"] / std) @ mean) / 4.0, rtol=1e-6)  # tonic 1
    assert not np.delete(enc.bias, inputs).any()


def test_conductance_linearisation_is_first_order_exact_at_the_operating_point():
    trained = _trained({}, graph=small_layered(), task="MountainCarContinuous-v0")
    policy, theta = trained.policy, trained.theta
    leak, matrix, b, exact = linear_form(policy, theta)
    assert not exact
    net = policy.network
    v_star, s_star = operating_point(policy, theta)
    spiking = np.isfinite(net.threshold)
    w = net.weights * np.exp(policy.unpack(theta)["log_weight"])
    src, tgt = net.graph.sources, net.graph.targets

    def rhs(v, s):      # Eq. 5 membrane right-hand side, by hand: gleak (vleak - V) + sum w g (E - V)
        g = np.where(spiking[src], s[src], 1.0 / (1.0 + np.exp(-net.sigma * (v[src] - net.mu))))
        return net.gleak * (net.vleak - v) + np.bincount(tgt, w * g * (net.reversal - v[tgt]), 5)

    linear = lambda v, s: -leak * v + b + matrix @ np.where(spiking, s, v)
    np.testing.assert_allclose(linear(v_star, s_star), rhs(v_star, s_star), atol=1e-6)
    rng = np.random.default_rng(0)
    dv, ds = rng.standard_normal(5), rng.standard_normal(5)
    errors = [np.abs(linear(v_star + h * dv, s_star + h * ds) - rhs(v_star + h * dv, s_star + h * ds)).max()
              for h in (1e-2, 1e-3)]
    assert errors[1] < errors[0] / 50            # second order: the error shrinks with h^2


def test_linearised_export_reports_its_fidelity():
    report = nir_fidelity(_trained({}), episodes=1, max_steps=50)
    assert not report.exact and report.steps == 50
    assert np.isfinite(report.action_rmse) and len(report.reward_nir) == 1


def test_baseline_is_refused_naming_what_nir_holds():
    with pytest.raises(ConstraintError, match="NIR holds LIF, CubaLIF, LI"):
        to_nir(MLPPolicy(2, 1, hidden=4), theta=np.zeros(MLPPolicy(2, 1, hidden=4).n_params))


def test_missing_extra_names_it(monkeypatch):
    real = importlib.util.find_spec
    monkeypatch.setattr(importlib.util, "find_spec", lambda name, *a: None if name == "nirtorch" else real(name, *a))
    with pytest.raises(ConstraintError, match=r"nirtorch.*brain-topokit\[export\]"):
        to_nir(SNNPolicy.from_graph(small_layered(), 2, 1), theta=np.zeros(12))
