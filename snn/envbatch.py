"""B environments of one task stepped together: the stepping half of a lockstep rollout.

:func:`env_batch` picks the implementation. :class:`GymEnvBatch` calls ``env.step`` on each
environment (any gymnasium environment). :class:`MujocoEnvBatch` serves gymnasium MuJoCo tasks whose
observation and reward are functions of the joint state alone (HalfCheetah-v5/-v4): it calls
``mujoco.mj_step`` on each environment's own ``MjData`` and computes observations and rewards for the
whole batch with numpy, bit-identical to gymnasium's ``env.step``. That skips gymnasium's per-step
Python (action checks, info dicts, ``np.concatenate``) and ``mj_rnePostConstraint``, which only fills
force outputs (``cacc``, ``cfrc_*``) that ``mj_step`` never reads: measured on 64 HalfCheetah-v5
environments round robin, about 40 -> 30 us per env step (a bare ``mj_step`` loop: 29). Resets always go through gymnasium's
``env.reset(seed=...)``, so reset noise is gymnasium's own.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np


class EnvBatch:
    """Environments made by ``make`` on demand (the first one at once, for its spaces); env ``i`` is
    row ``i``. Subclasses implement :meth:`step`."""

    def __init__(self, make, first=None):
        self._make = make
        self.envs = []
        self._add(make() if first is None else first)

    @property
    def observation_space(self):
        return self.envs[0].observation_space

    @property
    def action_space(self):
        return self.envs[0].action_space

    def _add(self, env):
        self.envs.append(env)

    def reset(self, seeds) -> np.ndarray:
        """Reset env ``i`` with ``seeds[i]`` (creating envs as needed); observations (B, obs_dim) float64."""
        while len(self.envs) < len(seeds):
            self._add(self._make())
        obs = np.empty((len(seeds),) + self.observation_space.shape)
        for i, seed in enumerate(seeds):
            obs[i] = self.envs[i].reset(seed=int(seed))[0]
        return obs

    def step(self, rows, actions) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Step env ``rows[j]`` with ``actions[j]``; (observations (k, obs_dim), rewards (k,), ended (k,))."""
        raise NotImplementedError

    def close(self):
        for env in self.envs:
            env.close()
        self.envs = []


class GymEnvBatch(EnvBatch):
    """Any gymnasium environment, through its own ``env.step``; an episode ends on termination or truncation."""

    def step(self, rows, actions):
        k = len(rows)
        obs = np.empty((k,) + self.observation_space.shape)
        rewards, ended = np.empty(k), np.empty(k, bool)
        for j, i in enumerate(rows):
            obs[j], rewards[j], terminated, truncated, _ = self.envs[i].step(actions[j])
            ended[j] = terminated or truncated
        return obs, rewards, ended


@dataclass(frozen=True)
class ForwardRunOutcome:
    """Observation and reward of a forward-running task (gymnasium's HalfCheetah): obs = (qpos[skip:],
    qvel) concatenated, reward = forward_weight * dx/dt - ctrl_weight * sum(action^2); it never ends.
    Parameters are read from the env instance, so make kwargs are respected."""

    skip: int
    forward_weight: float
    ctrl_weight: float
    dt: float

    @classmethod
    def of(cls, env) -> ForwardRunOutcome:
        return cls(int(env._exclude_current_positions_from_observation), env._forward_reward_weight,
                   env._ctrl_cost_weight, env.dt)

    def __call__(self, x_before, state, actions):
        """``state`` (k, nq + nv) after the step, ``x_before`` (k,) qpos[0] before it."""
        x_velocity = (state[:, 0] - x_before) / self.dt
        rewards = self.forward_weight * x_velocity - self.ctrl_weight * np.sum(np.square(actions), axis=1)
        return state[:, self.skip:], rewards, np.zeros(len(state), bool)


def _state_only_tasks() -> dict:
    """Unwrapped env class -> builder of its outcome function; add Hopper/Walker-like tasks here."""
    from gymnasium.envs.mujoco import half_cheetah_v4, half_cheetah_v5

    return {half_cheetah_v5.HalfCheetahEnv: ForwardRunOutcome.of, half_cheetah_v4.HalfCheetahEnv: ForwardRunOutcome.of}


class MujocoEnvBatch(EnvBatch):
    """Steps ``mujoco.mj_step(model, data, nstep=frame_skip)`` on each env's own MjData (through numpy
    views of qpos/qvel/ctrl made once per env), then computes all observations and rewards at once,
    bit-identical to gymnasium's ``env.step``. ``make`` must give an unwrapped env of a supported class."""

    def __init__(self, make, first=None):
        import mujoco

        self._mj_step = mujoco.mj_step
        self._sims = []
        super().__init__(make, first)
        env = self.envs[0]
        self._outcome = _state_only_tasks()[type(env)](env)
        self._frame_skip = env.frame_skip
        self._nq, self._nv = env.model.nq, env.model.nv

    def _add(self, env):
        super()._add(env)
        data = env.data
        self._sims.append((env.model, data, data.qpos, data.qvel, data.ctrl))

    def step(self, rows, actions):
        nq, frame_skip, mj_step = self._nq, self._frame_skip, self._mj_step
        x_before = np.empty(len(rows))
        state = np.empty((len(rows), nq + self._nv))
        for j, i in enumerate(rows):
            model, data, qpos, qvel, ctrl = self._sims[i]
            x_before[j] = qpos[0]
            ctrl[:] = actions[j]
            mj_step(model, data, nstep=frame_skip)
            state[j, :nq] = qpos
            state[j, nq:] = qvel
        return self._outcome(x_before, state, actions)

    def close(self):
        super().close()
        self._sims = []


def env_batch(make) -> EnvBatch:
    """:class:`MujocoEnvBatch` when ``make()`` gives an unwrapped env of a supported class (a wrapper
    could change observations, rewards or episode ends, so wrapped envs keep ``env.step``), else
    :class:`GymEnvBatch`."""
    first = make()
    if getattr(first, "unwrapped", None) is first and type(first) in _state_only_tasks():
        return MujocoEnvBatch(make, first)
    return GymEnvBatch(make, first)
