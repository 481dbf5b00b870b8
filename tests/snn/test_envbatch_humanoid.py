"""MujocoEnvBatch on Humanoid-v4/-v5 and HumanoidStandup-v4/-v5 is bit-identical to gymnasium's env.step:
observations (cinert, cvel, qfrc_actuator, cfrc_ext after mj_rnePostConstraint), rewards (healthy,
control and contact terms in float64, gymnasium's operation order) and terminations, over thousands of
random-action steps with resets when an episode ends, with default and non-default make kwargs."""

import numpy as np
import pytest

from snn.envbatch import GymEnvBatch, MujocoEnvBatch, env_batch
from snn.tasks import ARSConfig, Task, get_task

V5_OFF = dict(include_cinert_in_observation=False, include_qfrc_actuator_in_observation=False,
              exclude_current_positions_from_observation=False)


def _make(env_id, **kwargs):
    return Task(env_id, env_id, ARSConfig(), env_kwargs=kwargs).make


def _compare(env_id, kwargs, n_envs, steps, scale):
    """Step both batches with the same random actions (``scale`` x the action box); a row whose
    episode ends is reset in both with a fresh seed. Returns (steps compared, episode ends seen)."""
    make = _make(env_id, **kwargs)
    fast, slow = MujocoEnvBatch(make), GymEnvBatch(make)
    seeds = np.arange(n_envs) + 100
    assert np.array_equal(fast.reset(seeds), slow.reset(seeds))
    rng = np.random.default_rng(sum(map(ord, env_id)))
    high = fast.action_space.high
    rows, ends, next_seed = np.arange(n_envs), 0, 1000
    for t in range(steps):
        # all rows, then rows dropping out of the batch for a while (as finished rollouts do)
        rows = np.arange(n_envs) if t % 100 < 70 else np.arange(0, n_envs, 2)
        actions = scale * rng.uniform(-high, high, (rows.size, high.size))
        if t % 3 == 0:
            actions = actions.astype(np.float32)  # what a policy may hand over
        (obs, rewards, ended), (obs_g, rewards_g, ended_g) = fast.step(rows, actions), slow.step(rows, actions)
        assert obs.shape == obs_g.shape == (rows.size,) + fast.observation_space.shape
        assert np.array_equal(obs, obs_g), (env_id, t)
        assert np.array_equal(rewards, rewards_g), (env_id, t, rewards - rewards_g)
        assert np.array_equal(ended, ended_g), (env_id, t)
        for i in rows[ended]:
            ends += 1
            next_seed += 1
            assert np.array_equal(fast.envs[i].reset(seed=next_seed)[0], slow.envs[i].reset(seed=next_seed)[0])
    fast.close()
    slow.close()
    return ends


@pytest.mark.parametrize("env_id", ["Humanoid-v4", "Humanoid-v5", "HumanoidStandup-v4", "HumanoidStandup-v5"])
def test_default_tasks_are_bit_identical_to_gym_step(env_id):
    ends = _compare(env_id, {}, n_envs=4, steps=500, scale=1.0)
    if env_id.startswith("Humanoid-"):
        assert ends >= 20  # random actions fell the humanoid within ~25 steps: resets were exercised


@pytest.mark.parametrize("env_id, kwargs", [
    ("Humanoid-v5", {**V5_OFF, "contact_cost_weight": 1e-3, "contact_cost_range": (0.0, 0.5), "healthy_reward": -2.0,
                     "healthy_z_range": (0.8, 2.1), "frame_skip": 3}),
    ("Humanoid-v5", {"terminate_when_unhealthy": False, "include_cfrc_ext_in_observation": False,
                     "include_cvel_in_observation": False}),
    ("Humanoid-v4", {"terminate_when_unhealthy": False, "exclude_current_positions_from_observation": False,
                     "ctrl_cost_weight": 0.7, "forward_reward_weight": 3.0}),
    ("HumanoidStandup-v5", {**V5_OFF, "impact_cost_weight": 1e-4, "impact_cost_range": (0.5, 3.0),
                            "ctrl_cost_weight": 0.3, "uph_cost_weight": 2.0}),
])
def test_non_default_kwargs_are_bit_identical_to_gym_step(env_id, kwargs):
    _compare(env_id, kwargs, n_envs=2, steps=150, scale=1.0)


def test_env_batch_picks_mujoco_for_the_humanoid_tasks():
    for name in ("Humanoid-v4", "Humanoid-v5", "HumanoidStandup-v4", "HumanoidStandup-v5"):
        batch = env_batch(get_task(name).make)
        assert type(batch) is MujocoEnvBatch, name
        batch.close()


def test_standup_v4_impact_cost_is_capped_like_gymnasium():
    """Random actions never reach v4's cap of 10 on the impact cost: check its branch on made-up forces."""
    from snn.envbatch import StandupOutcome

    env = get_task("HumanoidStandup-v4").make()
    out = StandupOutcome.of(env)
    assert out.impact_range is None
    rng = np.random.default_rng(3)
    obs = rng.uniform(0, 1.5, (64, 376))
    actions = rng.uniform(-0.4, 0.4, (64, 17))
    cfrc = rng.standard_normal((64, 84)) * np.geomspace(1, 1e5, 64)[:, None]
    rewards = out(None, None, obs, actions, cfrc)[1]
    for j in range(64):  # gymnasium's HumanoidStandupEnv.step (v4), term by term
        uph_cost = (obs[j, 0] - 0) / env.model.opt.timestep
        quad_ctrl_cost = 0.1 * np.square(actions[j]).sum()
        quad_impact_cost = min(0.5e-6 * np.square(cfrc[j]).sum(), 10)
        assert rewards[j] == uph_cost - quad_ctrl_cost - quad_impact_cost + 1
    assert (0.5e-6 * np.square(cfrc).sum(axis=1) > 10).sum() > 10
    env.close()
