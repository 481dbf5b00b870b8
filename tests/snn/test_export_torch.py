"""snn.export.to_torch (issue 33, part 2): the torch module acts as our simulator does, step for step,
over a real 1,000-step HalfCheetah-v5 episode (NET-31/46/49 and a select candidate), on batches and on
every optional trainable block; its spike is trainable (a gradient reaches every synapse of the
graph and no non-edge); without torch the export names the extra."""

from __future__ import annotations

import numpy as np
import pytest

torch = pytest.importorskip("torch", reason="needs PyTorch (the export extra: pip install 'brain-topokit[export]')")
gym = pytest.importorskip("gymnasium", reason="needs gymnasium")

from topokit.errors import ConstraintError  # noqa: E402
from topokit.examples import small_layered  # noqa: E402

import snn.export  # noqa: E402
from atlas import presets  # noqa: E402
from snn import MLPPolicy, SNNPolicy  # noqa: E402
from snn.encoding import to_action_space  # noqa: E402
from snn.export import to_torch  # noqa: E402

TASK = "HalfCheetah-v5"   # 17 observations, 6 actions, episodes of exactly 1,000 steps
TOLERANCE = 1e-5


@pytest.fixture(autouse=True)
def _one_thread():
    threads = torch.get_num_threads()
    torch.set_num_threads(1)
    yield
    torch.set_num_threads(threads)


def _graph(name, connectome=None):
    if name == "select":
        import topokit

        return topokit.select(connectome.graph, top=1).candidates[0].layered
    return {"NET-31": presets.net31, "NET-46": presets.net46, "NET-49": presets.net49}[name]()


def _policy_and_theta(graph, seed=0, obs_dim=17, act_dim=6, **kwargs):
    """A policy with random parameters that make it act: init_params plus random output and log weights."""
    policy = SNNPolicy.from_graph(graph, obs_dim, act_dim, **kwargs)
    rng = np.random.default_rng(seed)
    theta = policy.init_params(seed)
    blocks = policy.unpack(theta)            # views: writing them writes theta
    blocks["output"][...] = rng.standard_normal(blocks["output"].shape)
    blocks["log_weight"][...] = 0.3 * rng.standard_normal(blocks["log_weight"].shape)
    return policy, theta


def _normaliser(env, steps=200):
    """A realistic observation normaliser: mean and std of a random-action rollout."""
    obs = [env.reset(seed=123)[0]]
    for _ in range(steps):
        obs.append(env.step(env.action_space.sample())[0])
    obs = np.asarray(obs)
    return obs.mean(axis=0), obs.std(axis=0) + 1e-3


def _episode_difference(policy, theta, mean, std, env, steps=1000):
    """Drive our controller and the torch module with the observations of one real episode (the env
    stepped with our policy's actions); return the largest action difference and our spike count."""
    ctrl = policy.controller(theta[None])
    module = to_torch(policy, theta, mean, std, action_bounds=(env.action_space.low, env.action_space.high))
    low, high = env.action_space.low.astype(np.float64), env.action_space.high.astype(np.float64)
    obs, _ = env.reset(seed=0)
    state, worst, spikes, taken = None, 0.0, 0, 0
    with torch.no_grad():
        for _ in range(steps):
            ours = to_action_space(ctrl.act((obs[None] - mean) * (1.0 / std)), low, high)
            theirs, state = module(torch.from_numpy(obs[None]), state)
            worst = max(worst, float(np.abs(theirs.numpy() - ours).max()))
            spikes += int(ctrl.fired.sum())
            obs, _, terminated, truncated, _ = env.step(ours[0])
            taken += 1
            if terminated or truncated:
                break
    assert np.array_equal(state[0].numpy()[0], ctrl.v[:, 0])   # potentials bit-identical at the end
    return worst, spikes, taken


@pytest.mark.parametrize("name", ["NET-31", "NET-46", "NET-49", "select"])
def test_actions_match_our_simulator_over_a_real_episode(name, request):
    connectome = request.getfixturevalue("connectome") if name == "select" else None
    policy, theta = _policy_and_theta(_graph(name, connectome))
    env = gym.make(TASK)
    try:
        mean, std = _normaliser(env)
        worst, spikes, taken = _episode_difference(policy, theta, mean, std, env)
    finally:
        env.close()
    assert taken == 1000
    assert spikes > 1000                      # the comparison is about a network that spikes
    assert worst <= TOLERANCE, f"{name}: max action difference {worst:.3g}"


@pytest.mark.parametrize("kwargs", [{"train": ("leak", "sigma", "mu", "bias")}, {"readout": "all", "tonic": 0.7},
                                    {"models": {"hidden": "lif"}}],
                         ids=["every-trainable-block", "readout-all", "lif-hidden"])
def test_batches_and_optional_blocks_match(kwargs):
    policy = SNNPolicy.from_graph(presets.net31(), 5, 2, **kwargs)
    rng = np.random.default_rng(1)
    theta = policy.init_params(0) + 0.2 * rng.standard_normal(policy.n_params)
    module = to_torch(policy, theta)
    copies = [policy.controller(theta[None]) for _ in range(3)]   # our controller, one episode each
    state, worst = None, 0.0
    with torch.no_grad():
        for _ in range(200):
            obs = 2.0 * rng.standard_normal((3, 5))
            theirs, state = module(torch.from_numpy(obs), state)
            ours = np.concatenate([c.act(obs[b:b + 1]) for b, c in enumerate(copies)])
            worst = max(worst, float(np.abs(theirs.numpy() - ours).max()))
    assert worst <= TOLERANCE


def test_plain_torch_reductions_stay_close():
    policy, theta = _policy_and_theta(presets.net31(), obs_dim=5, act_dim=2)
    exact, fast = to_torch(policy, theta), to_torch(policy, theta, exact=False)
    obs = torch.from_numpy(np.random.default_rng(2).standard_normal((4, 5)))
    with torch.no_grad():
        assert torch.allclose(exact(obs)[0], fast(obs)[0], atol=1e-4)


def test_a_gradient_reaches_every_synapse_on_the_edges_and_none_off_them():
    graph = presets.net31()
    policy, theta = _policy_and_theta(graph)
    module = to_torch(policy, theta)
    with torch.no_grad():     # a bias current on the motor neurons, so that every LIF neuron spikes
        module.encoder.neuron_bias[torch.tensor(graph.layer_indices("motor"))] = 1.0
    rng = np.random.default_rng(3)
    state, loss = None, 0.0
    for _ in range(30):
        action, state = module(torch.from_numpy(rng.standard_normal((2, 17))), state)
        loss = loss + (action ** 2).sum()
    loss.backward()
    syn = module.synapses
    edge = syn.mask.bool()
    grad = syn.weight.grad
    assert int(edge.sum()) == graph.n_edges
    assert bool((grad[torch.tensor(graph.sources), torch.tensor(graph.targets)] != 0).all())
    assert bool((grad[~edge] == 0).all()) and int((~edge).sum()) > 0
    graded = ~np.isfinite(policy.network.threshold[graph.sources])   # sigma, mu act on graded synapses only
    on_graded = (torch.tensor(graph.sources[graded]), torch.tensor(graph.targets[graded]))
    for p in (syn.sigma, syn.mu):
        assert bool((p.grad[on_graded] != 0).all()) and bool((p.grad[~edge] == 0).all())
    for p in (module.encoder.projection, module.readout.linear.weight, syn.gleak):
        assert bool((p.grad != 0).any())


def test_the_surrogate_is_the_fast_sigmoid():
    from snn.export.pytorch import FastSigmoidSpike

    x = torch.tensor([-0.2, 0.0, 0.3], requires_grad=True)
    spikes = FastSigmoidSpike.apply(x, 10.0)
    spikes.sum().backward()
    assert spikes.tolist() == [0.0, 1.0, 1.0]
    assert torch.allclose(x.grad, 1.0 / (1.0 + 10.0 * x.detach().abs()) ** 2)


def test_a_trained_object_is_accepted():
    from types import SimpleNamespace

    policy, theta = _policy_and_theta(small_layered(), obs_dim=2, act_dim=1)
    trained = SimpleNamespace(policy=policy, theta=theta, obs_mean=np.array([0.1, -0.2]), obs_std=np.array([2.0, 0.5]))
    obs = np.array([[0.4, 0.1]])
    action, _ = snn.export.to_torch(trained)(torch.from_numpy(obs))
    expected = policy.controller(theta[None]).act((obs - trained.obs_mean) / trained.obs_std)
    assert np.abs(action.detach().numpy() - expected).max() <= TOLERANCE


def test_refusals():
    with pytest.raises(ConstraintError, match="spiking policies.*MLPPolicy"):
        to_torch(MLPPolicy(2, 1), np.zeros(MLPPolicy(2, 1).n_params))
    policy = SNNPolicy.from_graph(small_layered(), 2, 1)
    with pytest.raises(ConstraintError, match="needs the policy's parameters"):
        to_torch(policy)


def test_without_torch_the_export_names_the_extra(monkeypatch):
    real = snn.export.importlib.util.find_spec
    monkeypatch.setattr(snn.export.importlib.util, "find_spec", lambda name, *a: None if name == "torch" else real(name, *a))
    with pytest.raises(ConstraintError, match=r"torch.*pip install 'brain-topokit\[export\]'"):
        to_torch(SNNPolicy.from_graph(small_layered(), 2, 1), np.zeros(12))
