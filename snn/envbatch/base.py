"""The batch interface (:class:`EnvBatch`: env ``i`` is row ``i``, created on demand) and its general
implementation through each environment's own ``env.step`` (:class:`GymEnvBatch`)."""

from __future__ import annotations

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
