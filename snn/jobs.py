"""Where whole training jobs run: the one job executor of :func:`snn.score`, the paper's study and the
topology race.

A job is one call ``fn(item)`` (one (graph, seed) training run); whole jobs travel, never single
rollouts or steps. Backends (:data:`JOB_BACKENDS`):

- ``processes``: this machine's processes: ``jobs=1`` runs them one after another in this process,
  ``jobs>1`` in that many worker processes (forkserver);
- ``ray``: every job is a Ray task asking for ``cpus_per_job`` CPUs, on the cluster of
  ``RAY_ADDRESS`` when that is set (``auto``: the ``ray start --head`` of this machine), else on a
  new local Ray of its own bound to 127.0.0.1 (:func:`snn.evaluator.connect_ray`).

:func:`run_jobs` yields ``(index, result, failure)`` in completion order; ``failure`` is None or a
:class:`JobFailure` (the job raised, or its worker died). Ctrl-C / SIGTERM stop every worker; jobs that
checkpoint resume next time.
"""

from __future__ import annotations

import traceback
from collections.abc import Callable, Iterator, Sequence
from dataclasses import dataclass
from numbers import Integral

from topokit.validation import Interval, Options, validate_params

JOB_BACKENDS = ("processes", "ray")


@dataclass(frozen=True)
class JobFailure:
    """Why a job produced no result: the exception's type and message, and its traceback."""

    message: str
    traceback: str = ""


def _call(fn, item):
    try:
        return fn(item), None
    except Exception as exc:  # a job's failure is data; KeyboardInterrupt still stops everything
        return None, JobFailure(f"{type(exc).__name__}: {exc}", traceback.format_exc())


@validate_params(backend=Options(JOB_BACKENDS, "job backend"), jobs=Interval(Integral, 1),
                 cpus_per_job=Interval(Integral, 1))
def run_jobs(fn: Callable, items: Sequence, *, backend: str = "processes", jobs: int = 1,
             cpus_per_job: int = 1) -> Iterator[tuple[int, object, JobFailure | None]]:
    """Run ``fn(item)`` for every item, whole jobs each (see the module docstring).

    Parameters
    ----------
    fn : callable
        One job, ``fn(item) -> result``; a module-level function when the jobs leave this process
        (``jobs > 1`` or ``backend="ray"``), so that it pickles.
    items : sequence
        The jobs' arguments.
    backend : {"processes", "ray"}
        Worker processes of this machine, or Ray tasks (:func:`snn.evaluator.connect_ray`).
    jobs : int
        Local worker processes (1: in this process, one after another).
    cpus_per_job : int
        CPUs a Ray task asks for (a job playing its rollouts with that many processes).

    Yields
    ------
    tuple
        ``(index, result, failure)`` in completion order: ``index`` into ``items``, ``result`` (None
        when the job failed) and ``failure`` (None or a :class:`JobFailure`, a record of why).

    Examples
    --------
    >>> sorted(run_jobs(abs, [-2, 3]))
    [(0, 2, None), (1, 3, None)]
    >>> index, result, failure = next(run_jobs(int, ["x"]))
    >>> result is None and failure.message.startswith("ValueError")
    True
    """
    if not items:
        return
    if backend == "ray":
        yield from _ray(fn, items, cpus_per_job)
    elif jobs == 1 or len(items) == 1:
        for i, item in enumerate(items):
            yield (i, *_call(fn, item))
    else:
        yield from _pool(fn, items, min(jobs, len(items)))


def _pool(fn, items, n_procs: int):
    from concurrent.futures import ProcessPoolExecutor, as_completed
    from concurrent.futures.process import BrokenProcessPool

    from snn.evaluator import process_context

    with ProcessPoolExecutor(n_procs, mp_context=process_context()) as pool:
        futures = {pool.submit(_call, fn, item): i for i, item in enumerate(items)}
        try:
            for future in as_completed(futures):
                try:
                    yield (futures[future], *future.result())
                except BrokenProcessPool as exc:  # a worker died (e.g. a native crash)
                    yield futures[future], None, JobFailure(f"worker process died ({exc})")
        except BaseException:  # interrupted: stop the workers too
            for future in futures:
                future.cancel()
            for proc in list(getattr(pool, "_processes", {}).values()):
                proc.terminate()
            raise


def _ray(fn, items, cpus_per_job: int):
    from snn.evaluator import connect_ray

    ray = connect_ray()
    remote = ray.remote(num_cpus=cpus_per_job, max_retries=0)(_call)
    refs = {remote.remote(fn, item): i for i, item in enumerate(items)}
    waiting = list(refs)
    try:
        while waiting:
            done, waiting = ray.wait(waiting, num_returns=1)
            try:
                yield (refs[done[0]], *ray.get(done[0]))
            except ray.exceptions.RayError as exc:  # the task's worker died
                yield refs[done[0]], None, JobFailure(f"Ray task failed ({type(exc).__name__}: {exc})")
    except BaseException:
        for ref in waiting:
            ray.cancel(ref, force=True)
        raise
