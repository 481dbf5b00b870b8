"""Lockstep rollouts: B policies (e.g. the 2N perturbations of one ARS iteration) advance together,
one batched policy step for all of them, each in its own environment of one :mod:`snn.envbatch`
batch (stepped through MuJoCo directly where that is bit-identical to gymnasium's ``env.step``);
episodes end independently (the finished copies are dropped from the batch). An observation that
is not finite (an unstable simulation) ends that episode without the reward of the faulty step,
and is counted.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from topokit.errors import ConstraintError

from snn.encoding import check_box, to_action_space
from snn.envbatch import env_batch
from snn.errors import SpecMismatchError
from snn.policies import Policy
from snn.tasks import Task, get_task


@dataclass(frozen=True)
class EpisodeBatch:
    """Per episode: return, length, whether it ended on a non-finite observation, and the sum and
    sum of squares of the raw observations its policy saw (for the ARS normaliser)."""

    returns: np.ndarray
    lengths: np.ndarray
    nan: np.ndarray
    obs_sum: np.ndarray
    obs_sumsq: np.ndarray

    @staticmethod
    def concat(batches) -> EpisodeBatch:
        return EpisodeBatch(*(np.concatenate([getattr(b, f) for b in batches])
                              for f in ("returns", "lengths", "nan", "obs_sum", "obs_sumsq")))


def check_seeds(params, seeds) -> tuple[np.ndarray, np.ndarray]:
    """``params`` as (B, P) and ``seeds`` as B integers, one reset seed per episode."""
    params = np.atleast_2d(params)
    seeds = np.asarray(seeds)
    if seeds.shape != (params.shape[0],) or not np.issubdtype(seeds.dtype, np.integer):
        raise ConstraintError(f"give one integer reset seed per parameter row: {params.shape[0]} rows, "
                              f"seeds of shape {seeds.shape} and dtype {seeds.dtype}")
    return params, seeds


class RolloutWorker:
    """A policy and a batch of environments of one task (:func:`~snn.envbatch.env_batch`); :meth:`run`
    plays one episode per row of ``params`` in lockstep. Used in-process, in worker processes and as a Ray actor."""

    def __init__(self, policy: Policy, task: Task | str, env_factory=None):
        self.task = get_task(task)
        self.policy = policy
        self._make = env_factory or self.task.make
        self.envs = env_batch(self._make)
        obs_dim = check_box(self.envs.observation_space, "observation")
        act_dim = check_box(self.envs.action_space, "action")
        if (obs_dim, act_dim) != (policy.obs_dim, policy.act_dim):
            raise SpecMismatchError(
                f"the policy maps {policy.obs_dim} observations to {policy.act_dim} actions but the environment "
                f"has {obs_dim} observations and {act_dim} actions; build the policy for this task "
                "(e.g. SNNPolicy.from_graph(graph, *task.spaces()))")
        self.low = self.envs.action_space.low.astype(np.float64)
        self.high = self.envs.action_space.high.astype(np.float64)

    def run(self, params, seeds, mean, std, *, max_steps: int, reward_shift: float = 0.0) -> EpisodeBatch:
        """One episode per row of ``params`` (B, P), environment ``b`` reset with ``seeds[b]``;
        observations normalised by ``(o - mean) / std``; ``reward_shift`` is subtracted per step."""
        params, seeds = check_seeds(params, seeds)
        batch, dim = params.shape[0], self.policy.obs_dim
        obs = self.envs.reset(seeds)
        returns, lengths = np.zeros(batch), np.zeros(batch, np.int64)
        nan = ~np.isfinite(obs).all(axis=1)
        obs_sum, obs_sumsq = np.zeros((batch, dim)), np.zeros((batch, dim))
        active = np.flatnonzero(~nan)
        ctrl = self.policy.controller(params[active])
        mean, inv_std = np.asarray(mean, np.float64), 1.0 / np.asarray(std, np.float64)
        for t in range(max_steps):
            if not active.size:
                break
            o = obs[active]
            obs_sum[active] += o
            obs_sumsq[active] += o * o
            actions = to_action_space(ctrl.act((o - mean) * inv_std), self.low, self.high)
            obs[active], rewards, ended = self.envs.step(active, actions)
            bad = ~(np.isfinite(obs[active]).all(axis=1) & np.isfinite(rewards))
            r = np.where(bad, 0.0, rewards - reward_shift)
            returns[active] += r
            lengths[active] += 1
            nan[active] = bad
            done = ended | bad
            if done.any():
                keep = np.flatnonzero(~done)
                active = active[keep]
                ctrl.keep(keep)
        return EpisodeBatch(returns, lengths, nan, obs_sum, obs_sumsq)

    def close(self):
        self.envs.close()
