"""Where rollouts run (:data:`ROLLOUT_BACKENDS`): this machine's processes (one worker: this process)
or Ray actors.

Every backend runs the same :class:`~snn.rollout.RolloutWorker`. A batch of B episodes is split
into contiguous chunks, one per worker, and each worker plays its whole chunk in lockstep and
answers with one message (never one message per step: a per-step pipe round trip makes two
processes slower than one). Results are concatenated in row order, so a row's episode depends
only on its parameters and seed, not on which worker played it.
"""

from __future__ import annotations

import multiprocessing as mp
import os
from numbers import Integral

import numpy as np

from topokit.errors import ConstraintError
from topokit.validation import Interval, Options, validate_params

from snn.rollout import EpisodeBatch, RolloutWorker, check_seeds

ROLLOUT_BACKENDS = ("processes", "ray")


PRELOAD = ("snn.scoring",)  # what a training job imports: numpy, numba, gymnasium, the policies, ARS


def process_context():
    """The multiprocessing context of worker pools: forkserver where there is one, else spawn. The
    forkserver imports :data:`PRELOAD` once, so every worker forked from it starts with them imported
    (without it each worker of each pool spends seconds importing before its first job)."""
    if "forkserver" not in mp.get_all_start_methods():
        return mp.get_context("spawn")
    context = mp.get_context("forkserver")
    context.set_forkserver_preload(list(PRELOAD))
    return context


def connect_ray(num_cpus: int | None = None):
    """``ray``, initialised if it is not yet: the cluster of ``RAY_ADDRESS`` when that is set
    (``RAY_ADDRESS=auto``: the Ray that ``ray start --head`` runs on this machine), else a new local
    Ray of its own with ``num_cpus`` CPUs (None: all), bound to 127.0.0.1 only. A new one is never
    shared by accident: another process's Ray on this machine stops when that process ends, so it is
    joined only when asked for. A cluster is joined as it is (it refuses ``num_cpus``); an address
    that answers nothing raises :class:`ConstraintError` at once."""
    try:
        import ray
    except ImportError as exc:  # pragma: no cover - depends on the environment
        raise ConstraintError("backend='ray' needs ray: pip install 'brain-topokit[ray]'") from exc
    if ray.is_initialized():
        return ray
    quiet = {"include_dashboard": False, "log_to_driver": False}
    address = os.environ.get("RAY_ADDRESS")
    if not address:
        ray.init(address="local", num_cpus=num_cpus, _node_ip_address="127.0.0.1", **quiet)
        return ray
    if address != "auto":
        _check_reachable(address)
    try:
        ray.init(address=address, **quiet)
    except ConnectionError as exc:
        raise ConstraintError(f"no Ray cluster answers at RAY_ADDRESS={address!r} ({exc}); start one with "
                              "`ray start --head` or unset RAY_ADDRESS for a local Ray") from exc
    return ray


def _check_reachable(address: str, timeout: float = 3.0) -> None:
    """Raise ConstraintError unless ``host:port`` of a Ray address (``ray://`` prefix allowed) accepts a
    TCP connection within ``timeout`` seconds (``ray.init`` would otherwise retry for minutes)."""
    import socket

    host, _, port = address.removeprefix("ray://").rpartition(":")
    try:
        socket.create_connection((host or "127.0.0.1", int(port)), timeout=timeout).close()
    except (OSError, ValueError) as exc:
        raise ConstraintError(f"no Ray cluster answers at RAY_ADDRESS={address!r} ({exc}); start one with "
                              "`ray start --head` or unset RAY_ADDRESS for a local Ray") from exc


_WORKER: RolloutWorker | None = None


def _init_process(policy, task, env_factory):
    global _WORKER
    _WORKER = RolloutWorker(policy, task, env_factory)


def _run_in_process(args):
    params, seeds, mean, std, max_steps, shift = args
    return _WORKER.run(params, seeds, mean, std, max_steps=max_steps, reward_shift=shift)


class Evaluator:
    """Plays batches of episodes with one backend: this machine's processes or Ray actors.

    Every backend runs the same :class:`~snn.rollout.RolloutWorker`. A batch of B episodes is split
    into contiguous chunks, one per worker, each played whole and answered in one message (never
    one message per step); results are concatenated in row order, so a row's episode depends only
    on its parameters and seed, not on the backend or the number of workers. Use it as a context
    manager, or call :meth:`close`.

    Parameters
    ----------
    policy : Policy
        The policy (sent once to every worker).
    task : Task or str
        The task.
    workers : int, default 1
        Worker processes or Ray actors (>= 1); ``backend="processes"`` with one worker plays in this
        process.
    backend : {'processes', 'ray'}, default 'processes'
        Where the rollouts run (``ray``: the cluster of ``RAY_ADDRESS``, else a local Ray, see
        :func:`snn.evaluator.connect_ray`).
    env_factory : callable, optional
        ``env_factory() -> gymnasium.Env`` replacing ``task.make``; it must pickle for processes.

    Raises
    ------
    topokit.errors.UnknownNameError
        An unknown ``backend``.
    topokit.errors.ConstraintError
        ``workers`` below 1, or a Ray cluster that does not answer.
    snn.errors.SpecMismatchError
        A policy that does not fit the task (checked in this process before any worker starts).

    Examples
    --------
    >>> import numpy as np
    >>> from snn import Evaluator, LinearPolicy
    >>> with Evaluator(LinearPolicy(2, 1), "MountainCarContinuous-v0") as evaluator:
    ...     batch = evaluator.run(np.zeros((4, 2)), np.arange(4), np.zeros(2), np.ones(2), max_steps=20)
    >>> batch.lengths.tolist(), evaluator.backend
    ([20, 20, 20, 20], 'closed')
    """

    @validate_params(workers=Interval(Integral, 1), backend=Options(ROLLOUT_BACKENDS, "rollout backend"))
    def __init__(self, policy, task, *, workers: int = 1, backend: str = "processes", env_factory=None):
        self.backend, self.workers = backend, workers
        self._inline = backend == "processes" and workers == 1
        if self._inline:
            self._local = RolloutWorker(policy, task, env_factory)
        elif backend == "processes":
            RolloutWorker(policy, task, env_factory).close()  # fail fast, in this process, on bad specs
            self._pool = process_context().Pool(workers, initializer=_init_process, initargs=(policy, task, env_factory))
        else:
            actor = connect_ray(workers).remote(RolloutWorker)
            self._actors = [actor.remote(policy, task, env_factory) for _ in range(workers)]

    def run(self, params, seeds, mean, std, *, max_steps: int, reward_shift: float = 0.0) -> EpisodeBatch:
        """Play one episode per row of ``params`` on the backend (:meth:`RolloutWorker.run`).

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
        if self._inline:
            return self._local.run(params, seeds, mean, std, max_steps=max_steps, reward_shift=reward_shift)
        params, seeds = check_seeds(params, seeds)
        chunks = [c for c in np.array_split(np.arange(len(params)), self.workers) if len(c)]
        jobs = [(params[c], seeds[c], mean, std, max_steps, reward_shift) for c in chunks]
        if self.backend == "processes":
            return EpisodeBatch.concat(self._pool.map(_run_in_process, jobs, chunksize=1))
        import ray

        futures = [a.run.remote(p, s, m, sd, max_steps=n, reward_shift=r)
                   for a, (p, s, m, sd, n, r) in zip(self._actors, jobs)]
        return EpisodeBatch.concat(ray.get(futures))

    def close(self):
        """Stop the workers and close their environments (a second call does nothing)."""
        if self.backend == "closed":
            return
        if self._inline:
            self._local.close()
        elif self.backend == "processes":
            self._pool.close()
            self._pool.join()
        else:
            import ray

            for a in self._actors:
                ray.kill(a)
        self.backend = "closed"

    def __enter__(self):
        return self

    def __exit__(self, *exc):
        self.close()
