"""Training: learning on a toy task and on MountainCarContinuous, determinism, checkpoint/resume,
process and Ray backends equal to local, NaN observations, bad input."""

import warnings

import gymnasium as gym
import numpy as np
import pytest

from topokit.errors import ConstraintError, UnknownNameError
from topokit.layered import LayeredGraph

from snn import checkpoint as ckpt
from snn.errors import CheckpointError, SpecMismatchError
from snn.evaluator import Evaluator
from snn.policies import LinearPolicy, SNNPolicy
from snn.rollout import RolloutWorker
from snn.tasks import ARSConfig, Protocol, Task, get_task
from snn.training import train
from tests.support.envs import Tracking

TOY = Task("Tracking", "tracking", ARSConfig(8, 4, 0.05, 0.1), max_episode_steps=30)
TOY_PROTOCOL = Protocol(steps=8 * 2 * 30 * 40, eval_every=4800, eval_episodes=8)


def toy_graph():
    # 2 input -> 3 hidden -> 2 motor, plus a hidden loop
    src = [0, 0, 1, 1, 2, 3, 4, 2, 3, 4, 4]
    dst = [2, 3, 3, 4, 5, 5, 6, 6, 4, 2, 3]
    signs = [1, 1, -1, 1, 1, -1, 1, -1, 1, 1, -1]
    return LayeredGraph(tuple("abcdefg"), ("input", "input", "hidden", "hidden", "hidden", "motor", "motor"),
                        src, dst, np.linspace(0.5, 1.5, 11), signs, name="toy")


def push_pull_graph():
    """Two input neurons onto one motor neuron, one excitatory and one inhibitory synapse."""
    return LayeredGraph(("a", "b", "c"), ("input", "input", "motor"), [0, 1], [2, 2], [1.0, 1.0], [1, -1], name="pp")


def test_snn_learns_the_tracking_task_and_keeps_its_topology():
    graph = push_pull_graph()
    policy = SNNPolicy.from_graph(graph, 2, 1)
    result = train(policy, TOY, seed=0, protocol=TOY_PROTOCOL, env_factory=Tracking, progress=False)
    # from -5.8 (zero action) clearly up; the optimum is 0
    assert result.eval_mean[-1] > result.eval_mean[0] + 0.15 * abs(result.eval_mean[0])
    dense = policy.network.dense_weights(policy.synapse_weights(result.theta))
    edges = np.zeros_like(dense, bool)
    edges[graph.sources, graph.targets] = True
    assert np.all(dense[edges] > 0) and np.all(dense[~edges] == 0)
    assert not np.allclose(result.theta[:graph.n_edges], 0)  # the weights were trained

    toy = toy_graph()  # a graph with hidden neurons and a loop: trained weights still only on its edges
    policy = SNNPolicy.from_graph(toy, 2, 1)
    result = train(policy, TOY, seed=0, protocol=Protocol(steps=2000, eval_every=1000, eval_episodes=2),
                   env_factory=Tracking, progress=False)
    dense = policy.network.dense_weights(policy.synapse_weights(result.theta))
    edges = np.zeros_like(dense, bool)
    edges[toy.sources, toy.targets] = True
    assert np.all(dense[edges] > 0) and np.all(dense[~edges] == 0) and result.iterations >= 2


def test_mountaincar_short_run_improves_reward():
    task = get_task("MountainCarContinuous-v0")
    policy = LinearPolicy(*task.spaces())
    result = train(policy, task, seed=0, protocol=Protocol(steps=40_000, eval_every=10_000, eval_episodes=3),
                   progress=False)
    assert result.eval_mean[0] == pytest.approx(0.0, abs=1e-9)   # zero policy: no force, no reward
    assert result.eval_mean.max() > 50                             # reached the flag
    assert result.train_steps >= 40_000 and result.steps_per_s > 0


def test_same_seed_same_curve_and_resume_equals_uninterrupted(tmp_path):
    policy = SNNPolicy.from_graph(toy_graph(), 2, 1)
    kwargs = dict(seed=3, protocol=Protocol(steps=8 * 2 * 30 * 6, eval_every=1000, eval_episodes=4),
                  env_factory=Tracking, progress=False)
    full = train(policy, TOY, **kwargs)
    again = train(policy, TOY, **kwargs)
    assert np.array_equal(full.eval_mean, again.eval_mean) and np.array_equal(full.theta, again.theta)
    path = tmp_path / "run.npz"
    part = train(policy, TOY, checkpoint=path, stop_after=2, **kwargs)
    assert part.iterations == 2 and path.exists()
    resumed = train(policy, TOY, checkpoint=path, **kwargs)
    assert resumed.iterations == full.iterations
    assert np.array_equal(resumed.theta, full.theta)
    assert np.array_equal(resumed.eval_mean, full.eval_mean) and np.array_equal(resumed.eval_steps, full.eval_steps)
    other = train(policy, TOY, **{**kwargs, "seed": 4})
    assert not np.array_equal(other.theta, full.theta)


def test_corrupted_or_foreign_checkpoint_is_refused(tmp_path):
    policy = SNNPolicy.from_graph(toy_graph(), 2, 1)
    kwargs = dict(seed=0, protocol=Protocol(steps=2000, eval_every=1000, eval_episodes=2), env_factory=Tracking,
                  progress=False)
    path = tmp_path / "run.npz"
    train(policy, TOY, checkpoint=path, stop_after=1, **kwargs)
    with pytest.raises(CheckpointError, match="another configuration"):
        train(policy, TOY, checkpoint=path, **{**kwargs, "seed": 1})
    data = bytearray(path.read_bytes())
    data[len(data) // 2] ^= 0xFF
    path.write_bytes(bytes(data))
    with pytest.raises(CheckpointError):
        train(policy, TOY, checkpoint=path, **kwargs)
    path.write_bytes(b"not a checkpoint")
    with pytest.raises(CheckpointError, match="cannot be read"):
        ckpt.load(path)


def test_nan_observations_end_the_episode_and_are_counted():
    policy = SNNPolicy.from_graph(toy_graph(), 2, 1)
    worker = RolloutWorker(policy, TOY, lambda: Tracking(nan_every=2))
    seeds = np.array([2, 3, 4, 5])
    batch = worker.run(np.repeat(policy.init_params(0)[None], 4, 0), seeds, np.zeros(2), np.ones(2), max_steps=30)
    assert batch.nan.tolist() == [True, False, True, False]
    assert batch.lengths.tolist() == [3, 30, 3, 30]
    assert np.all(np.isfinite(batch.returns)) and np.all(np.isfinite(batch.obs_sum))
    result = train(policy, TOY, seed=0, protocol=Protocol(steps=3000, eval_every=1000, eval_episodes=4),
                   env_factory=lambda: Tracking(nan_every=2), progress=False)
    assert result.nan_episodes > 0 and np.all(np.isfinite(result.theta))


def test_bad_input_errors():
    with pytest.raises(UnknownNameError, match="HalfCheetah-v5"):
        get_task("HalfCheetah-v9")
    with pytest.raises(SpecMismatchError, match="17 observations and 6 actions"):
        RolloutWorker(SNNPolicy.from_graph(toy_graph(), 2, 1), "HalfCheetah-v5")
    with pytest.raises(UnknownNameError):
        Evaluator(LinearPolicy(2, 1), TOY, backend="spark", env_factory=Tracking)
    with pytest.raises(SpecMismatchError, match="not a flat Box"):
        RolloutWorker(LinearPolicy(2, 1), TOY, lambda: _discrete_env())
    worker = RolloutWorker(LinearPolicy(2, 1), TOY, Tracking)
    with pytest.raises(ConstraintError, match="one integer reset seed per parameter row: 4 rows"):
        worker.run(np.zeros((4, 2)), [0, 1], np.zeros(2), np.ones(2), max_steps=5)
    with pytest.raises(ConstraintError, match="dtype float"):
        worker.run(np.zeros((2, 2)), [0.5, 1.5], np.zeros(2), np.ones(2), max_steps=5)
    for bad in ({"steps": 0}, {"eval_every": 0}, {"eval_episodes": 0}, {"max_episode_steps": 0}):
        with pytest.raises(ConstraintError, match=f"must be >= 1.*{next(iter(bad))}"):
            Protocol(**bad)


def _discrete_env():
    env = Tracking()
    env.action_space = gym.spaces.Discrete(3)
    return env


def _mc_batch(evaluator, policy):
    rng = np.random.default_rng(0)
    params = 0.5 * rng.standard_normal((6, policy.n_params))
    return evaluator.run(params, np.arange(6), np.array([-0.5, 0.0]), np.array([0.5, 0.02]), max_steps=200)


def test_process_backend_equals_local():
    task = get_task("MountainCarContinuous-v0")
    policy = SNNPolicy.from_graph(toy_graph(), *task.spaces())
    with Evaluator(policy, task) as local, Evaluator(policy, task, workers=2, backend="processes") as procs:
        a, b = _mc_batch(local, policy), _mc_batch(procs, policy)
    assert np.array_equal(a.returns, b.returns) and np.array_equal(a.obs_sum, b.obs_sum)


def test_ray_backend_equals_local():
    ray = pytest.importorskip("ray")
    task = get_task("MountainCarContinuous-v0")
    policy = SNNPolicy.from_graph(toy_graph(), *task.spaces())
    ray.init(num_cpus=2, include_dashboard=False, log_to_driver=False)
    try:
        with Evaluator(policy, task) as local, Evaluator(policy, task, workers=2, backend="ray") as actors:
            a, b = _mc_batch(local, policy), _mc_batch(actors, policy)
    finally:
        ray.shutdown()
    assert np.array_equal(a.returns, b.returns) and np.array_equal(a.lengths, b.lengths)


def test_hillclimb_optimizer_improves_the_tracking_task():
    policy = LinearPolicy(2, 1)
    result = train(policy, Task("Tracking", "tracking", ARSConfig(noise=0.3), max_episode_steps=30), seed=0,
                   protocol=Protocol(steps=10 * 30 * 40, eval_every=3000, eval_episodes=8), optimizer="hillclimb",
                   env_factory=Tracking, progress=False)
    assert result.eval_mean[-1] > 0.5 * result.eval_mean[0]   # from -5.8 to well above -2.9 (optimum 0)
    with pytest.raises(UnknownNameError, match="optimizer"):
        train(policy, TOY, optimizer="adam", env_factory=Tracking, progress=False)


def test_a_v4_task_is_made_without_gymnasiums_out_of_date_warning():
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        get_task("Humanoid-v4").make().close()
    assert not [w for w in caught if "out of date" in str(w.message)]


def test_every_task_builds_with_flat_box_spaces():
    from snn.tasks import TASKS

    sizes = {name: task.spaces() for name, task in TASKS.items()}
    assert sizes["HalfCheetah-v5"] == (17, 6) and sizes["MountainCarContinuous-v0"] == (2, 1)
    assert sizes["Humanoid-v5"][1] == 17 and sizes["HumanoidStandup-v4"][1] == 17
    assert all(task.max_episode_steps <= 1000 for task in TASKS.values())
    assert get_task("halfcheetah-v5") is TASKS["HalfCheetah-v5"]


def test_connect_ray_joins_a_cluster_as_it_is_and_starts_its_own_loopback_one_otherwise(monkeypatch):
    """A cluster (RAY_ADDRESS; ``auto`` for one running here) refuses num_cpus, so it is joined without;
    without RAY_ADDRESS a new local Ray of our own (address="local") gets num_cpus, bound to 127.0.0.1,
    so two processes on one machine never share (and kill) each other's Ray. ray.init is recorded."""
    import socket

    ray = pytest.importorskip("ray")
    from snn.evaluator import connect_ray

    calls = []
    monkeypatch.setattr(ray, "is_initialized", lambda: False)
    monkeypatch.setattr(ray, "init", lambda **kw: calls.append(kw))
    with socket.socket() as listener:  # a loopback "cluster" that accepts connections
        listener.bind(("127.0.0.1", 0))
        listener.listen()
        monkeypatch.setenv("RAY_ADDRESS", f"127.0.0.1:{listener.getsockname()[1]}")
        connect_ray(2)
    monkeypatch.setenv("RAY_ADDRESS", "auto")
    connect_ray(2)
    monkeypatch.delenv("RAY_ADDRESS")
    connect_ray(2)
    assert calls[0]["address"].startswith("127.0.0.1:") and "num_cpus" not in calls[0]
    assert calls[1]["address"] == "auto" and "num_cpus" not in calls[1]
    assert calls[2]["address"] == "local" and calls[2]["num_cpus"] == 2 and calls[2]["_node_ip_address"] == "127.0.0.1"
