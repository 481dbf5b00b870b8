"""The seed authors' greedy hill-climber (thomasaimondy/Mouse-Topology-SNN, see shared data README):
perturb every parameter with Gaussian noise of scale nu, score the candidate on a filter of
``episodes`` episodes by the mean of its ``worst`` returns, and keep it only if that score beats the
best so far. Offered so users can compare it with ARS under the same budget and interface.
"""

from __future__ import annotations

import numpy as np

from topokit.errors import ConstraintError
from topokit.validation import check_number

from snn.ars import directions, episode_seeds
from snn.tasks import ARSConfig


class HillClimb:
    name = "hillclimb"

    def __init__(self, config: ARSConfig, seed: int, *, episodes: int = 10, worst: int = 5):
        if not 1 <= worst <= episodes:
            raise ConstraintError(f"hill-climbing needs 1 <= worst <= episodes, got worst={worst}, episodes={episodes}")
        check_number("noise", config.noise, low=0, low_inclusive=False)
        self.config, self.seed, self.episodes, self.worst = config, int(seed), episodes, worst
        self.best = -np.inf

    def propose(self, theta, iteration: int):
        # the first iteration scores the initial parameters themselves
        step = 0.0 if iteration == 0 else self.config.noise
        self._candidate = theta + step * directions(self.seed, iteration, 1, theta.size)[0]
        return np.repeat(self._candidate[None], self.episodes, axis=0), episode_seeds(self.seed, 1, iteration, self.episodes)

    def update(self, theta, returns):
        score = float(np.sort(returns)[:self.worst].mean())
        if score > self.best:
            self.best = score
            return self._candidate
        return theta

    def state(self) -> dict:
        return {"best": self.best}

    def load_state(self, state: dict) -> None:
        self.best = float(state["best"])
