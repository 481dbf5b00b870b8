"""MountainCarBatch is bit-identical to gymnasium's MountainCarContinuous-v0 ``env.step``: from any
state of either precision (float64 just after reset, float32 after a step), for actions inside and
outside the box, at the walls, the speed limit and the goal; in whole episodes with rows dropping
out; and a RolloutWorker gives the same episodes with it as with GymEnvBatch."""

import gymnasium as gym
import numpy as np
import pytest

import snn.rollout
from snn.envbatch import GymEnvBatch, MountainCarBatch, env_batch
from snn.policies import LinearPolicy
from snn.rollout import RolloutWorker
from snn.tasks import ARSConfig, Task


def _make(**kwargs):
    return Task("MountainCarContinuous-v0", "MountainCarContinuous-v0", ARSConfig(), env_kwargs=kwargs).make


def _edge_states(rng, n):
    """Random states over and beyond the box, and values exactly at its edges (walls, speed limit, goal)."""
    p = rng.uniform(-1.3, 0.7, n)
    v = rng.uniform(-0.08, 0.08, n)
    edges_p = np.array([-1.2, -1.2, 0.6, 0.45, 0.45, -1.2 + 1e-9, 0.6 - 1e-9, 0.45 - 1e-9])
    edges_v = np.array([-0.01, 0.0, 0.07, 0.0, -1e-9, -0.07, 0.07, 0.07])
    near = rng.choice(np.r_[-1.2, 0.6, 0.45], n // 4) + rng.normal(0, 1e-6, n // 4)
    p[:n // 4], v[:n // 8] = near, rng.choice([-0.07, 0.07, 0.0], n // 8) + rng.normal(0, 1e-8, n // 8)
    p[-len(edges_p):], v[-len(edges_v):] = edges_p, edges_v
    return np.c_[p, v]


@pytest.mark.parametrize("goal_velocity", [0, 0.01])
@pytest.mark.parametrize("dtype", [np.float64, np.float32])
def test_one_step_from_any_state_is_bit_identical_to_gym_step(goal_velocity, dtype):
    rng = np.random.default_rng(0)
    make = _make(goal_velocity=goal_velocity)
    fast, reference = MountainCarBatch(make), make()
    n = 4000
    fast.reset(np.arange(n))
    states = _edge_states(rng, n).astype(dtype)
    actions = np.r_[rng.uniform(-1.5, 1.5, n - 4), -1.0, 1.0, -2.0, np.nan][:, None]
    if dtype is np.float32:  # lands exactly on float32(0.45) at rest: the goal test made in float32 says done
        p = np.float32(0.45)
        states[0] = p, -np.float32(0.0015 - 0.0025 * np.cos(np.float64(np.float32(3) * p)))
        actions[0] = 2.0
    for env, state in zip(fast.envs, states):
        env.state = state.copy()
    obs, rewards, ended = fast.step(np.arange(n), actions)
    for i in range(n):
        reference.state = states[i].copy()
        o, r, terminated, truncated, _ = reference.step(actions[i])
        assert np.array_equal(obs[i], o, equal_nan=True) and not truncated, (i, states[i], actions[i])
        assert (rewards[i] == r or np.isnan(r) and np.isnan(rewards[i])) and ended[i] == terminated, i
        assert fast.envs[i].state.dtype == np.float32 and np.array_equal(fast.envs[i].state, o, equal_nan=True)
    if dtype is np.float32:
        assert ended[0] == (goal_velocity == 0) and obs[0, 0] == np.float32(0.45) and float(np.float32(0.45)) < 0.45
    assert ended.any() and (obs[:, 0] == np.float32(-1.2)).any() and (np.abs(obs[:, 1]) == np.float32(0.07)).any()


def test_whole_episodes_with_rows_dropping_out_are_bit_identical():
    make = _make()
    fast, slow = MountainCarBatch(make), GymEnvBatch(make)
    seeds = np.arange(6)
    assert np.array_equal(fast.reset(seeds), slow.reset(seeds))
    rng = np.random.default_rng(1)
    rows, velocity, goals = np.arange(6), np.zeros(6), 0
    for _ in range(999):
        push = np.where(velocity[rows] >= 0, 1.0, -1.0) * rng.uniform(0.2, 1.3, rows.size)  # pump energy
        (obs, rewards, ended), (obs_g, rewards_g, ended_g) = fast.step(rows, push[:, None]), slow.step(rows, push[:, None])
        assert np.array_equal(obs, obs_g) and np.array_equal(rewards, rewards_g) and np.array_equal(ended, ended_g)
        velocity[rows] = obs[:, 1]
        goals += ended.sum()
        rows = rows[~ended]
        if not rows.size:
            break
    assert goals == 6
    for batch in (fast, slow):  # some envs reset on their own, the others go on from where they stopped
        for i in (0, 3):
            batch.envs[i].reset(seed=10 + i)
    rows = np.arange(6)
    for _ in range(50):
        push = rng.uniform(-1, 1, (6, 1))
        assert all(np.array_equal(x, y) for x, y in zip(fast.step(rows, push), slow.step(rows, push)))
    assert all(np.array_equal(f.state, g.state) for f, g in zip(fast.envs, slow.envs))


def test_env_batch_picks_it_only_for_the_unwrapped_env():
    assert type(env_batch(_make())) is MountainCarBatch
    assert type(env_batch(lambda: gym.make("MountainCarContinuous-v0"))) is GymEnvBatch


def test_rollout_worker_gives_the_same_episodes_with_either_batch(monkeypatch):
    policy = LinearPolicy(2, 1)
    params = 3.0 * np.random.default_rng(2).standard_normal((8, policy.n_params))
    args = (params, np.arange(8), np.zeros(2), np.r_[0.5, 0.02])
    fast = RolloutWorker(policy, "MountainCarContinuous-v0")
    assert type(fast.envs) is MountainCarBatch
    monkeypatch.setattr(snn.rollout, "env_batch", GymEnvBatch)
    slow = RolloutWorker(policy, "MountainCarContinuous-v0")
    a, b = fast.run(*args, max_steps=999, reward_shift=0.1), slow.run(*args, max_steps=999, reward_shift=0.1)
    for field in ("returns", "lengths", "nan", "obs_sum", "obs_sumsq"):
        assert np.array_equal(getattr(a, field), getattr(b, field)), field
    assert (a.lengths < 999).any()
