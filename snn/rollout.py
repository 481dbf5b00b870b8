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
    """What a batch of episodes produced, one entry per episode (frozen).

    Parameters
    ----------
    returns : numpy.ndarray
        ``(B,)`` sum of the (shifted) rewards.
    lengths : numpy.ndarray
        ``(B,)`` int64 steps played.
    nan : numpy.ndarray
        ``(B,)`` bool, the episode ended on a non-finite observation or reward (that step's reward
        is not counted).
    obs_sum : numpy.ndarray
        ``(B, obs_dim)`` sum of the raw observations the policy saw (for the ARS normaliser).
    obs_sumsq : numpy.ndarray
        ``(B, obs_dim)`` sum of their squares.

    Examples
    --------
    >>> import numpy as np
    >>> from snn import LinearPolicy, RolloutWorker
    >>> worker = RolloutWorker(LinearPolicy(2, 1), "MountainCarContinuous-v0")
    >>> batch = worker.run(np.zeros((3, 2)), [0, 1, 2], np.zeros(2), np.ones(2), max_steps=50)
    >>> batch.returns, batch.lengths, batch.nan
    (array([0., 0., 0.]), array([50, 50, 50]), array([False, False, False]))
    >>> batch.obs_sum.shape
    (3, 2)
    >>> worker.close()
    """

    returns: np.ndarray
    lengths: np.ndarray
    nan: np.ndarray
    obs_sum: np.ndarray
    obs_sumsq: np.ndarray

    @staticmethod
    def concat(batches) -> EpisodeBatch:
        """Join batches into one, in the given order (how parallel workers' answers are merged).

        Parameters
        ----------
        batches : iterable of EpisodeBatch
            The batches.

        Returns
        -------
        EpisodeBatch
            Their episodes, concatenated.
        """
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


class _Running:
    """The episodes still running, compacted (row ``j`` is the batch's ``active[j]``): their current
    observations, observation sums and returns, each added to in the same order as per-episode
    arrays would be, so the totals are the same bits."""

    def __init__(self, obs):
        self.obs, self.obs_sum, self.obs_sumsq = obs, np.zeros(obs.shape), np.zeros(obs.shape)
        self.returns = np.zeros(len(obs))

    def finish(self, out: EpisodeBatch, active, done, bad, length: int):
        """Write the ``done`` episodes (rows of ``active``) into ``out``, after ``length`` steps."""
        rows = active[done]
        out.returns[rows], out.lengths[rows], out.nan[rows] = self.returns[done], length, bad[done]
        out.obs_sum[rows], out.obs_sumsq[rows] = self.obs_sum[done], self.obs_sumsq[done]

    def keep(self, keep):
        """Keep only rows ``keep``."""
        self.obs, self.obs_sum, self.obs_sumsq = self.obs[keep], self.obs_sum[keep], self.obs_sumsq[keep]
        self.returns = self.returns[keep]


class RolloutWorker:
    """Plays batches of episodes of one policy on one task, all copies in lockstep.

    :meth:`run` plays one episode per row of ``params``: every step, one batched policy call for all
    copies still running, each in its own environment (:func:`snn.envbatch.env_batch`; MuJoCo
    tasks are stepped directly where that is bit-identical to gymnasium). Episodes end
    independently; one that meets a non-finite observation ends without that step's reward and is
    flagged. Used in-process, in worker processes and as a Ray actor (:class:`snn.Evaluator`).

    Parameters
    ----------
    policy : Policy
        The policy; its ``obs_dim`` and ``act_dim`` must match the task.
    task : Task or str
        The task (a name of :data:`snn.TASKS`).
    env_factory : callable, optional
        ``env_factory() -> gymnasium.Env`` replacing ``task.make`` (e.g. a wrapped environment).

    Raises
    ------
    snn.errors.SpecMismatchError
        A policy whose sizes do not fit the environment, or a space that is not a flat Box.
    topokit.errors.UnknownNameError
        An unknown task name.

    Examples
    --------
    >>> import numpy as np
    >>> from snn import LinearPolicy, RolloutWorker
    >>> worker = RolloutWorker(LinearPolicy(2, 1), "MountainCarContinuous-v0")
    >>> push = np.array([[0.0, 10.0], [0.0, 10.0]])   # u = 10 * velocity, clipped to the box
    >>> batch = worker.run(push, [0, 0], np.zeros(2), np.ones(2), max_steps=50)
    >>> batch.lengths.tolist(), bool(batch.returns[0] == batch.returns[1])   # same seed, same episode
    ([50, 50], True)
    >>> worker.close()
    >>> RolloutWorker(LinearPolicy(3, 1), "MountainCarContinuous-v0")
    Traceback (most recent call last):
    ...
    snn.errors.SpecMismatchError: the policy maps 3 observations to 1 actions but the environment has 2
    observations and 1 actions; build the policy for this task (e.g. SNNPolicy.from_graph(graph, ...))
    """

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
        """Play one episode per row of ``params``, all in lockstep.

        Parameters
        ----------
        params : array_like
            ``(B, P)`` parameter vectors, one episode each.
        seeds : array_like of int
            ``(B,)`` reset seeds; environment ``b`` is reset with ``seeds[b]``.
        mean : array_like
            ``(obs_dim,)`` observation mean of the normaliser.
        std : array_like
            ``(obs_dim,)`` observation std; policies see ``(o - mean) / std``.
        max_steps : int
            Episode length limit.
        reward_shift : float, default 0.0
            Subtracted from every reward (ARS's training-only survival-bonus removal).

        Returns
        -------
        EpisodeBatch
            Return, length, non-finite flag and observation sums of every episode, in row order.

        Raises
        ------
        topokit.errors.ConstraintError
            Not one integer seed per parameter row.
        """
        params, seeds = check_seeds(params, seeds)
        batch, dim = params.shape[0], self.policy.obs_dim
        obs = self.envs.reset(seeds)
        out = EpisodeBatch(np.zeros(batch), np.zeros(batch, np.int64), ~np.isfinite(obs).all(axis=1),
                           np.zeros((batch, dim)), np.zeros((batch, dim)))
        active = np.flatnonzero(~out.nan)
        run, step = _Running(obs[active]), 0
        ctrl = self.policy.controller(params[active])
        mean, inv_std = np.asarray(mean, np.float64), 1.0 / np.asarray(std, np.float64)
        for step in range(1, max_steps + 1):
            if not active.size:
                break
            o = run.obs
            run.obs_sum += o
            run.obs_sumsq += o * o
            actions = to_action_space(ctrl.act((o - mean) * inv_std), self.low, self.high)
            run.obs, rewards, ended = self.envs.step(active, actions)
            bad = ~(np.isfinite(run.obs).all(axis=1) & np.isfinite(rewards))
            run.returns += np.where(bad, 0.0, rewards - reward_shift)
            done = ended | bad
            if done.any():
                run.finish(out, active, done, bad, step)
                keep = np.flatnonzero(~done)
                active = active[keep]
                run.keep(keep)
                ctrl.keep(keep)
        run.finish(out, active, np.ones(len(active), bool), np.zeros(len(active), bool), step)
        return out

    def close(self):
        """Close the worker's environments."""
        self.envs.close()
