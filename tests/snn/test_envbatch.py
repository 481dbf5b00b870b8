"""Batched environments: MujocoEnvBatch is bit-identical to gymnasium's env.step (HalfCheetah-v5/-v4,
default and non-default make kwargs, rows dropping out), env_batch picks it only for supported
unwrapped envs, and a RolloutWorker gives the same EpisodeBatch with either batch class."""

import gymnasium as gym
import numpy as np
import pytest

import snn.rollout
from snn.envbatch import GymEnvBatch, MountainCarBatch, MujocoEnvBatch, env_batch
from snn.policies import LinearPolicy
from snn.rollout import RolloutWorker
from snn.tasks import ARSConfig, Task, get_task

NON_DEFAULT = dict(exclude_current_positions_from_observation=False, forward_reward_weight=2.0, ctrl_cost_weight=0.3)


def _make(env_id, **kwargs):
    return Task(env_id, env_id, ARSConfig(), env_kwargs=kwargs).make


def _active_rows(t):
    """All 3 rows, then rows 0 and 2, then row 2 alone."""
    return np.array([0, 1, 2] if t < 100 else [0, 2] if t < 200 else [2])


@pytest.mark.parametrize("env_id, kwargs", [
    ("HalfCheetah-v5", {}), ("HalfCheetah-v4", {}),
    ("HalfCheetah-v5", {**NON_DEFAULT, "frame_skip": 4}), ("HalfCheetah-v4", NON_DEFAULT),
])
def test_mujoco_batch_is_bit_identical_to_gym_step(env_id, kwargs):
    make = _make(env_id, **kwargs)
    fast, gym_batch = MujocoEnvBatch(make), GymEnvBatch(make)
    seeds = [7, 8, 9]
    assert np.array_equal(fast.reset(seeds), gym_batch.reset(seeds))
    rng = np.random.default_rng(0)
    for t in range(300):
        rows = _active_rows(t)
        actions = rng.uniform(-1, 1, (rows.size, 6))
        (obs, rewards, ended), (obs_g, rewards_g, ended_g) = fast.step(rows, actions), gym_batch.step(rows, actions)
        assert np.array_equal(obs, obs_g) and np.array_equal(rewards, rewards_g) and np.array_equal(ended, ended_g)
    assert obs.shape == (1, 18 if kwargs else 17) and not ended.any()
    fast.close()
    gym_batch.close()


def test_env_batch_picks_mujoco_only_for_supported_unwrapped_envs():
    assert type(env_batch(get_task("HalfCheetah-v5").make)) is MujocoEnvBatch
    assert type(env_batch(get_task("HalfCheetah-v4").make)) is MujocoEnvBatch
    assert type(env_batch(get_task("MountainCarContinuous-v0").make)) is MountainCarBatch
    assert type(env_batch(lambda: gym.make("HalfCheetah-v5"))) is GymEnvBatch  # wrappers keep env.step


def test_rollout_worker_gives_the_same_episodes_with_either_batch(monkeypatch):
    policy = LinearPolicy(17, 6)
    params = 0.3 * np.random.default_rng(1).standard_normal((4, policy.n_params))
    args = (params, np.arange(4), np.zeros(17), np.ones(17))
    fast = RolloutWorker(policy, "HalfCheetah-v5")
    assert type(fast.envs) is MujocoEnvBatch
    monkeypatch.setattr(snn.rollout, "env_batch", GymEnvBatch)
    slow = RolloutWorker(policy, "HalfCheetah-v5")
    assert type(slow.envs) is GymEnvBatch
    a, b = fast.run(*args, max_steps=150, reward_shift=0.5), slow.run(*args, max_steps=150, reward_shift=0.5)
    for field in ("returns", "lengths", "nan", "obs_sum", "obs_sumsq"):
        assert np.array_equal(getattr(a, field), getattr(b, field)), field
    fast.close()
    slow.close()
