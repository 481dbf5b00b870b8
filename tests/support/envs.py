"""Toy environments for the training tests: small, fast and with a known optimum (importable by
module name, so worker processes and Ray workers can unpickle them)."""

import gymnasium as gym
import numpy as np


class Tracking(gym.Env):
    """Observation uniform in [-1, 1]^2 each step; reward -(a - 0.8 o_0)^2; 30 steps. Optimum 0.
    ``nan_every``: episodes whose seed is divisible by it return a NaN observation at step 3."""

    def __init__(self, nan_every=0):
        self.observation_space = gym.spaces.Box(-1, 1, (2,))
        self.action_space = gym.spaces.Box(-1, 1, (1,))
        self.nan_every = nan_every

    def reset(self, seed=None, options=None):
        self.rng, self.t, self.seed = np.random.default_rng(seed), 0, seed
        self.obs = self.rng.uniform(-1, 1, 2)
        return self.obs, {}

    def step(self, action):
        reward = -float((action[0] - 0.8 * self.obs[0]) ** 2)
        self.t += 1
        self.obs = self.rng.uniform(-1, 1, 2)
        if self.nan_every and self.seed % self.nan_every == 0 and self.t == 3:
            self.obs = np.full(2, np.nan)
        return self.obs, reward, False, self.t >= 30, {}
