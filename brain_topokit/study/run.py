"""Run a study: every job of a :class:`~brain_topokit.study.grid.Grid`, each through :func:`snn.score`'s cache.

Each finished or failed job leaves one record, ``OUT/jobs/<task>/<architecture>/seed<k>-<grid
fingerprint>.json``, written atomically (temporary file, then ``os.replace``): ``status`` ``done``
with the :class:`~snn.training.TrainResult` (curves; the final parameters of a policy of at most
:data:`RECORD_MAX_PARAMS` numbers, else only their count, ``n_params``) and the hash of its
configuration (``config_hash``: :func:`snn.training.config_hash` of ``result.config``, the key of
:func:`snn.score`'s cache), or ``failed`` with the error and its traceback. Records are small JSON
files meant to be committed (``docs/study/jobs``), so a study continues on another machine: a done
record is reused only if its stored hash matches its content (else it is refused as ``*.corrupt``)
and, with the default runner, the configuration this code would train for the job now (else, e.g.
after a default changed, it is moved aside as ``*.stale`` and the job reruns). Running the study
again skips done jobs without touching them, retries
failed ones (``retry_failed``) and resumes an interrupted job from its checkpoint in ``OUT/cache``
(see :mod:`snn.scoring`). A job that raises (a simulator error, a bad topology) is recorded and the
study goes on; a job that takes the process down (``kill -9``) leaves no record and is rerun next time.

Backends: ``local`` runs ``jobs`` jobs at a time in worker processes (``jobs=1``: in this process);
``ray`` sends every job to Ray as a task (``ray.init(address=$RAY_ADDRESS)`` when that is set, so a
cluster shares the grid; ``OUT`` should then be on a shared file system for checkpoints to be reused).
"""

from __future__ import annotations

import time
import traceback
import warnings
from dataclasses import asdict, dataclass
from functools import cache
from pathlib import Path

from topokit.errors import ConstraintError

from brain_topokit.study.grid import REFERENCE, Grid, Job, policy_family, resolve, snn_options
from snn.jobs import run_jobs
from snn.training import ALGORITHM_VERSION, TrainResult, config_hash

#: The most policy parameters a record keeps. The SB3 baselines' networks (10^5-10^6 numbers, 7-35 MB
#: of JSON per job) are recorded by their count only, so the committed records stay small; their
#: parameters stay in :func:`snn.score`'s cache (``OUT/cache``).
RECORD_MAX_PARAMS = 100_000
#: why a done record of another configuration than its job's is set aside (as ``*.stale``)
STALE_REASON = "was trained with another configuration than this job's now (a default or the code changed)"


def set_aside_stale(paths, folder) -> None:
    """Move each record of ``paths`` (done under another configuration than its job has now) aside as
    ``*.stale``, kept for inspection, with one warning for all of them (``folder``: where they were)."""
    from topokit.files import move_aside

    paths = list(paths)
    if not paths:
        return
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        for path in paths:
            move_aside(path, STALE_REASON, suffix=".stale")
    warnings.warn(f"{len(paths)} records in {folder} were trained under another configuration than their jobs have "
                  "now (a default or the code changed): set aside as *.stale, those jobs train again", stacklevel=3)


@dataclass(frozen=True)
class JobRecord:
    """What one job left: ``status`` ``done`` (with ``result`` and the policy's parameter count
    ``n_params``) or ``failed`` (with ``error``). A result read back from a record that left its
    parameters out (more than :data:`RECORD_MAX_PARAMS`) has an empty ``theta``."""

    job: Job
    status: str
    wall_s: float
    result: TrainResult | None = None
    error: str | None = None
    traceback: str | None = None
    n_params: int | None = None

    def __post_init__(self):
        if self.n_params is None and self.result is not None:
            object.__setattr__(self, "n_params", int(self.result.theta.size))

    def to_dict(self, grid: Grid) -> dict:
        result = self.result.to_dict() if self.result is not None else None
        if result is not None and self.n_params > RECORD_MAX_PARAMS:
            result["theta"] = None
        return {"job": asdict(self.job), "status": self.status, "wall_s": self.wall_s,
                "protocol": asdict(grid.protocol), "netrand_seed": grid.netrand_seed, "ars": dict(grid.ars),
                "result": result, "n_params": self.n_params,
                "config_hash": config_hash(self.result.config) if self.result is not None else None,
                "error": self.error, "traceback": self.traceback, "algorithm_version": ALGORITHM_VERSION,
                "finished_at": time.strftime("%Y-%m-%dT%H:%M:%SZ", time.gmtime())}

    @classmethod
    def from_dict(cls, data: dict) -> JobRecord:
        result = data.get("result")
        if result is not None:
            result = TrainResult.from_dict({**result, "theta": result["theta"] or []})
        return cls(Job(**data["job"]), data["status"], float(data["wall_s"]), result, data.get("error"),
                   data.get("traceback"), data.get("n_params"))


@dataclass(frozen=True)
class StudyRun:
    """What :func:`run_study` did: every job's record and how many ran in this call."""

    out: Path
    records: tuple[JobRecord, ...]
    executed: int

    @property
    def failed(self) -> tuple[JobRecord, ...]:
        return tuple(r for r in self.records if r.status == "failed")


def record_path(out, grid: Grid, job: Job) -> Path:
    safe = job.architecture.replace("/", "_").replace(" ", "_")
    return Path(out) / "jobs" / job.task / safe / f"seed{job.seed}-{grid.fingerprint()}.json"


def read_job_record(path: Path) -> JobRecord | None:
    """The record at ``path``, or None if there is none, it cannot be read, fails its checksum or its
    stored configuration hash does not match its result's configuration (then it is moved aside as
    ``*.corrupt``), or it was made by another algorithm version (:data:`snn.training.ALGORITHM_VERSION`;
    moved aside as ``*.stale``). Every None case warns (but a missing file) and the job is run again. A
    record of another configuration than its job has now is returned: :func:`current_records` tells it apart."""
    from topokit.files import move_aside

    record, why, suffix = _load_record(path)
    if why is not None:
        move_aside(path, why, suffix=suffix)
    return record


def _load_record(path: Path) -> tuple[JobRecord | None, str | None, str]:
    """``(record, None, "")``; ``(None, None, "")`` for a missing file; ``(None, why, suffix)`` for one that
    :func:`read_job_record` sets aside (as ``path + suffix``). Nothing is moved."""
    from topokit.files import read_checked_json

    try:
        data = read_checked_json(path)
        record = JobRecord.from_dict(data)
    except FileNotFoundError:
        return None, None, ""
    except (ValueError, KeyError, TypeError) as exc:
        return None, f"cannot be read ({exc})", ".corrupt"
    if record.result is not None and data.get("config_hash") != config_hash(record.result.config):
        return None, "has a configuration hash that does not match its configuration", ".corrupt"
    if data.get("algorithm_version") != ALGORITHM_VERSION:
        return None, f"was made by algorithm version {data.get('algorithm_version')}, this is {ALGORITHM_VERSION}", ".stale"
    return record, None, ""


def adopt_records(grid: Grid, out, sources, *, copy: bool = True) -> dict[Job, Path]:
    """Copy into ``out`` every done record of the study folders ``sources`` that trained a job of ``grid``
    with no record in ``out`` under the very configuration the job has now (:func:`job_hashes`), whatever
    the folder's grid fingerprint (its ARS overrides): a study of other settings (``--tuned``) then trains
    only the jobs whose configuration changed. The sources are read, never changed. Returns
    ``{job: the record copied}``, the first match in ``sources`` order (``copy=False``: found, not copied)."""
    import shutil

    todo = [job for job in grid.jobs() if not record_path(out, grid, job).exists()]
    want = job_hashes(grid, todo)
    adopted = {}
    for job in todo:
        folder = record_path(Path(), grid, job).parent
        for path in (p for src in sources for p in sorted((Path(src) / folder).glob(f"seed{job.seed}-*.json"))):
            record = _load_record(path)[0]
            if record is not None and record.status == "done" and config_hash(record.result.config) == want[job]:
                if copy:
                    record_path(out, grid, job).parent.mkdir(parents=True, exist_ok=True)
                    shutil.copyfile(path, record_path(out, grid, job))
                adopted[job] = path
                break
    return adopted


def write_job_record(path: Path, data: dict) -> None:
    """``data`` with a checksum of its content (:func:`topokit.files.write_checked_json`)."""
    from topokit.files import write_checked_json

    path.parent.mkdir(parents=True, exist_ok=True)
    write_checked_json(path, data)


def score_arguments(grid: Grid, task: str, architecture: str, seeds) -> dict:
    """The arguments of :func:`snn.score` that train ``architecture`` on ``task`` for ``seeds`` in this
    grid. MLP/LSTM are sized to the reference network's (NET-46's) parameter count on the task."""
    entry = resolve(architecture, grid.netrand_seed)
    baseline_params = reference_params(task, grid.netrand_seed) if isinstance(entry, str) else None
    return {"graphs": {architecture: entry}, "task": task, "seeds": list(seeds), "protocol": grid.protocol,
            "ars": grid.row_ars(task, architecture, policy_family(architecture, grid.netrand_seed)), "baseline_params": baseline_params,
            "snn_options": snn_options(architecture)}


@cache
def reference_params(task: str, netrand_seed: int) -> int:
    """The reference network's SNN parameter count on ``task`` (built, with its calibration, once per task)."""
    from snn.policies import SNNPolicy
    from snn.tasks import get_task

    return SNNPolicy.from_graph(resolve(REFERENCE, netrand_seed), *get_task(task).spaces()).n_params


def job_hashes(grid: Grid, jobs) -> dict[Job, str]:
    """The configuration hash each of ``jobs`` trains under now (one policy built per task and architecture)."""
    from snn.scoring import configurations

    by_cell: dict[tuple[str, str], list[Job]] = {}
    for job in jobs:
        by_cell.setdefault((job.task, job.architecture), []).append(job)
    out = {}
    for (task, arch), cell in by_cell.items():
        configs = configurations(**score_arguments(grid, task, arch, [j.seed for j in cell]))
        out.update({j: config_hash(configs[arch, j.seed]) for j in cell})
    return out


def current_records(grid: Grid, out, *, check_configuration: bool = True) -> tuple[dict[Job, JobRecord], tuple[Job, ...]]:
    """The readable records of ``grid``'s jobs in ``out`` (:func:`read_job_record`), split into those that
    count and ``stale`` ones: done, but trained under another configuration than the job has now
    (:func:`job_hashes`; a default changed since). Nothing is moved. ``check_configuration=False``
    (a custom runner's records) counts every readable record."""
    found = {job: read_job_record(record_path(out, grid, job)) for job in grid.jobs()}
    found = {job: r for job, r in found.items() if r is not None}
    now = job_hashes(grid, [job for job, r in found.items() if r.status == "done"]) if check_configuration else {}
    stale = tuple(job for job in now if config_hash(found[job].result.config) != now[job])
    return {job: r for job, r in found.items() if job not in stale}, stale


def pending_line(grid: Grid, out, records=None) -> str:
    """What running ``grid`` in ``out`` would do, in one line: its jobs, those with a current record, the
    stale ones, and what the rest cost in core-hours (one job runs on one core), each at the median wall
    time of its cell's done records in ``out`` (current or stale; a cell with none is not estimated).
    ``records``: :func:`current_records` of ``grid`` in ``out`` if already read (it is computed otherwise)."""
    import statistics

    counted, stale = records if records is not None else current_records(grid, out)
    done = {job for job, record in counted.items() if record.status == "done"}
    walls: dict[tuple[str, str], list[float]] = {}
    for record in [r for r in counted.values() if r.status == "done"] + [
            read_job_record(record_path(out, grid, job)) for job in stale]:
        walls.setdefault((record.job.task, record.job.architecture), []).append(record.wall_s)
    per_cell = {cell: statistics.median(w) for cell, w in walls.items()}
    left = [job for job in grid.jobs() if job not in done]
    known = [job for job in left if (job.task, job.architecture) in per_cell]
    hours = sum(per_cell[job.task, job.architecture] for job in known) / 3600 if known else None
    return f"{len(grid.jobs())} job{'s' * (len(grid.jobs()) != 1)}, " + records_line(
        len(done), len(stale), len(left), hours, "per cell, the median wall time of its records in --out",
        unestimated=len(left) - len(known))


def records_line(current: int, stale: int, left: int, hours: float | None, basis: str, *, unestimated: int = 0) -> str:
    """The part of a run's start line after its job count (``topokit study paper``, ``topokit variance``):
    the ``current`` records, the ``stale`` ones set aside, and the core-hours of the ``left - unestimated``
    of the ``left`` jobs that can be estimated, on ``basis`` (None or nothing left: no estimate)."""
    line = (f"{current} with a current record in --out"
            + (f" ({stale} more trained under an older configuration: set aside and trained again)" if stale else ""))
    estimated = left - unestimated
    if hours is not None and estimated:
        which = f"the other {left}" if not unestimated else f"{estimated} of the other {left}"
        line += f"; {which} take about {hours:.1f} core-hours ({basis})"
    if unestimated:
        line += f"; {unestimated} in cells with no record in --out (not estimated)"
    return line


def run_job(job: Job, grid: Grid, cache_dir, *, workers: int = 1, progress: bool = False) -> TrainResult:
    """Train one job with :func:`snn.score` (cached by its configuration hash, resumable)."""
    from snn.scoring import score

    table = score(**score_arguments(grid, job.task, job.architecture, [job.seed]), workers=workers,
                  cache_dir=cache_dir, progress=progress)
    return table.results[0][0]


def _execute(args) -> JobRecord:
    """One study job as a record: done with its result, or failed with the error (the study goes on)."""
    runner, job, grid, cache_dir, workers, progress = args
    start = time.perf_counter()
    try:
        result = runner(job, grid, cache_dir, workers=workers, progress=progress)
    except Exception as exc:  # a job's failure is data; KeyboardInterrupt and SystemExit still stop the study
        return JobRecord(job, "failed", time.perf_counter() - start, error=f"{type(exc).__name__}: {exc}",
                         traceback=traceback.format_exc())
    return JobRecord(job, "done", time.perf_counter() - start, result=result)


def run_study(grid: Grid, out, *, backend: str = "processes", jobs: int = 1, workers: int = 1, progress: bool = True,
              retry_failed: bool = True, runner=None, records=None) -> StudyRun:
    """Run every job of ``grid`` not yet done in ``out`` (see the module docstring) and return all records.

    ``runner(job, grid, cache_dir, workers=, progress=) -> TrainResult`` trains one job (default
    :func:`run_job`); it must be a module-level function when ``jobs > 1`` or ``backend="ray"``. With
    the default runner a done record is reused only if it was trained under the configuration the job
    has now (:func:`job_hashes`); a custom runner's records are checked for integrity only. ``records``:
    :func:`current_records` of ``grid`` in ``out`` if already read (e.g. for :func:`pending_line`).
    """
    return run_studies([grid], out, backend=backend, jobs=jobs, workers=workers, progress=progress,
                       retry_failed=retry_failed, runner=runner, records=None if records is None else [records])[0]


def run_studies(grids, out, *, backend: str = "processes", jobs: int = 1, workers: int = 1, progress: bool = True,
                retry_failed: bool = True, runner=None, records=None) -> tuple[StudyRun, ...]:
    """:func:`run_study` of several grids at once: their pending jobs share one pool of ``jobs`` at a time
    (e.g. every candidate of a confirmation rung, :mod:`brain_topokit.study.confirm`), each grid's records
    in its own files (``record_path``: the grid's fingerprint). One :class:`StudyRun` per grid, in order.
    ``records``: per grid, its :func:`current_records` in ``out`` if already read."""
    from tqdm.auto import tqdm

    out, grids = Path(out), list(grids)
    if len({grid.fingerprint() for grid in grids}) < len(grids):
        raise ConstraintError("grids repeats a grid (the same fingerprint, so the same record files); give each once")
    check, runner = runner is None, runner or run_job
    cache_dir = str(out / "cache")
    if records is not None and len(records) != len(grids):
        raise ConstraintError(f"records gives {len(records)} grids' records for {len(grids)} grids; give one per grid")
    read = records if records is not None else [current_records(g, out, check_configuration=check) for g in grids]
    kept, pending = [], []
    for g, (grid, (found, stale)) in enumerate(zip(grids, read)):
        set_aside_stale((record_path(out, grid, job) for job in stale), out / "jobs")
        kept.append({job: r for job, r in found.items() if r.status == "done" or not retry_failed})
        pending += [(g, job) for job in grid.jobs() if job not in kept[g]]

    def finish(g: int, rec: JobRecord, bar) -> None:
        kept[g][rec.job] = rec
        write_job_record(record_path(out, grids[g], rec.job), rec.to_dict(grids[g]))
        if rec.status == "failed":
            bar.write(f"FAILED {rec.job.label}: {rec.error}")
        bar.update()

    total = sum(len(grid.jobs()) for grid in grids)
    with tqdm(total=total, initial=total - len(pending), desc="study", unit="job", disable=not progress) as bar:
        items = [(runner, job, grids[g], cache_dir, workers, progress and jobs == 1 and backend == "processes")
                 for g, job in pending]
        for index, rec, error in run_jobs(_execute, items, backend=backend, jobs=jobs, cpus_per_job=workers):
            g, job = pending[index]
            finish(g, rec if error is None else JobRecord(job, "failed", 0.0,
                                                          error=f"{error.message}; rerun the study to retry"), bar)
    return tuple(StudyRun(out, tuple(kept[g][j] for j in grid.jobs() if j in kept[g]),
                          sum(1 for h, _ in pending if h == g)) for g, grid in enumerate(grids))
