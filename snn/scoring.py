"""Score topologies by reward: ``snn.score(graphs, task=..., seeds=..., steps=...)``.

Every (entry x seed) is one training job (:func:`snn.training.train`). An entry is a LayeredGraph
(an SNN policy on it), an ARS baseline name (``linear``, ``mlp``, ``lstm``; MLP/LSTM sized to the
parameter count of the first SNN entry) or an SB3 baseline (``ppo``, ``recurrent-ppo``, see
:mod:`snn.sb3`; optional extra). Jobs run in ``jobs`` worker processes, each writes a
checkpoint after every iteration (an SB3 job: after every evaluation) and its result as JSON once
finished, both atomically, in ``cache_dir`` under the hash of the job's full configuration. Running
the same call again reads finished jobs from the cache and resumes unfinished ones from their
checkpoints, so nothing is lost after a ``kill -9``. A result record carries the SHA-256 of its content (:func:`topokit.files.write_checked_json`).
A damaged checkpoint, or a result file that is damaged, edited or has no checksum, is moved aside
(``*.corrupt``) with a warning and that job is rerun from scratch. Jobs run through :mod:`snn.jobs` (worker
processes or Ray tasks, whole jobs each).
"""

from __future__ import annotations

import json
import os
from dataclasses import dataclass, replace
from functools import partial
from numbers import Integral
from pathlib import Path

import numpy as np

from topokit.errors import ConstraintError
from topokit.files import move_aside, read_checked_json, write_checked_json
from topokit.layered import LayeredGraph
from topokit.validation import Boolean, InstanceOf, Interval, Options, Seeds, validate_params

from snn.errors import CheckpointError, ScoreError
from snn.jobs import JOB_BACKENDS
from snn.policies import BASELINES, SNNPolicy, make_baseline
from snn.sb3 import SB3_BASELINES, sb3_config, train_sb3
from snn.tasks import ARSConfig, ARSOverrides, Protocol, get_task
from snn.training import OPTIMIZERS, TrainResult, config_hash, run_config, train

DEFAULT_CACHE = Path(os.environ.get("SNN_CACHE", Path.home() / ".cache" / "topokit" / "score"))


@dataclass(frozen=True)
class ScoreTable:
    """Results of a scoring run (frozen): one :class:`~snn.training.TrainResult` per (entry, seed).

    Parameters
    ----------
    task : str
        The task's name.
    names : tuple of str
        The entries' names (graph names, baseline names or the keys of the dict passed to
        :func:`score`).
    seeds : tuple of int
        The training seeds.
    results : tuple of tuple of TrainResult
        ``results[i][k]``: entry ``i``, seed ``k``.

    References
    ----------
    .. [1] Wang, Y. et al. (2024). Brain topology improved spiking neural network for efficient
       reinforcement learning of continuous control. Front. Neurosci. 18:1325062, Section 4 and
       Table 1. https://doi.org/10.3389/fnins.2024.1325062

    Examples
    --------
    >>> import tempfile
    >>> from snn import Protocol, ScoreTable, score
    >>> from topokit.examples import small_layered
    >>> cache = tempfile.mkdtemp()  # finished jobs are kept here; a rerun reads them back
    >>> protocol = Protocol(eval_every=1000, eval_episodes=2, max_episode_steps=25)
    >>> table = score({"small": small_layered(), "linear": "linear"}, "MountainCarContinuous-v0", seeds=2,
    ...               steps=2000, protocol=protocol, cache_dir=cache, progress=False)
    >>> table.to_frame()[["graph", "n_seeds", "n_params"]]
        graph  n_seeds  n_params
    0   small        2        12
    1  linear        2         2
    >>> table.seed_frame().shape, table.curves().columns.tolist()
    ((4, 7), ['step', 'eval_mean', 'eval_std', 'graph', 'seed'])
    >>> ScoreTable.from_json(table.to_json()).names
    ('small', 'linear')
    """

    task: str
    names: tuple[str, ...]
    seeds: tuple[int, ...]
    results: tuple[tuple[TrainResult, ...], ...]   # results[i][k]: entry i, seed k

    def to_frame(self):
        """Return one row per entry: mean and std over seeds of the final score and of the AUC.

        Returns
        -------
        pandas.DataFrame
            Columns ``graph``, ``task``, ``n_seeds``, ``final_mean``, ``final_std``, ``auc_mean``,
            ``auc_std``, ``steps_per_s`` (mean over seeds), ``n_params`` and ``nan_episodes`` (sum).
        """
        import pandas as pd

        rows = []
        for name, runs in zip(self.names, self.results):
            final = np.array([r.final_mean for r in runs])
            auc = np.array([r.auc for r in runs])
            rows.append({"graph": name, "task": self.task, "n_seeds": len(runs), "final_mean": final.mean(),
                         "final_std": final.std(), "auc_mean": auc.mean(), "auc_std": auc.std(),
                         "steps_per_s": float(np.mean([r.steps_per_s for r in runs])),
                         "n_params": len(runs[0].theta), "nan_episodes": int(sum(r.nan_episodes for r in runs))})
        return pd.DataFrame(rows)

    def to_json(self) -> str:
        """Return every result (curves, final parameters) as JSON.

        Returns
        -------
        str
            A JSON object with ``task``, ``names``, ``seeds`` and ``results`` (:meth:`TrainResult.to_dict`
            per run); :meth:`from_json` reads it back exactly.
        """
        return json.dumps({"task": self.task, "names": list(self.names), "seeds": list(self.seeds),
                           "results": [[r.to_dict() for r in runs] for runs in self.results]})

    @classmethod
    def from_json(cls, text: str) -> ScoreTable:
        """Read a table back from :meth:`to_json`'s text.

        Parameters
        ----------
        text : str
            What :meth:`to_json` returned.

        Returns
        -------
        ScoreTable
            The table.
        """
        data = json.loads(text)
        return cls(data["task"], tuple(data["names"]), tuple(data["seeds"]),
                   tuple(tuple(TrainResult.from_dict(r) for r in runs) for runs in data["results"]))

    def seed_frame(self):
        """Return one row per (entry, seed).

        Returns
        -------
        pandas.DataFrame
            Columns ``graph``, ``seed``, ``final_mean``, ``final_std``, ``auc``, ``steps_per_s`` and
            ``train_steps``.
        """
        import pandas as pd

        return pd.DataFrame([{"graph": name, "seed": seed, "final_mean": r.final_mean, "final_std": r.final_std,
                              "auc": r.auc, "steps_per_s": r.steps_per_s, "train_steps": r.train_steps}
                             for name, runs in zip(self.names, self.results) for seed, r in zip(self.seeds, runs)])

    def curves(self):
        """Return every learning curve in one long table.

        Returns
        -------
        pandas.DataFrame
            One row per evaluation of every run: ``step``, ``eval_mean``, ``eval_std``, ``graph``,
            ``seed``.
        """
        import pandas as pd

        frames = [r.to_frame().assign(graph=name, seed=seed)
                  for name, runs in zip(self.names, self.results) for seed, r in zip(self.seeds, runs)]
        return pd.concat(frames, ignore_index=True)

    def plot(self, ax=None):
        """Plot each entry's mean evaluation curve over seeds, with a +-std band across seeds.

        Seeds evaluate at slightly different steps (episodes end unevenly), so their curves are
        interpolated onto one grid of 50 points first.

        Parameters
        ----------
        ax : matplotlib.axes.Axes, optional
            Where to draw. Default: a new 6 x 4 in figure.

        Returns
        -------
        matplotlib.axes.Axes
            The axes, with one line per entry and a legend.
        """
        import matplotlib.pyplot as plt

        ax = ax or plt.subplots(figsize=(6, 4))[1]
        for name, runs in zip(self.names, self.results):
            # seeds evaluate at slightly different steps (episodes end unevenly): interpolate onto one grid
            steps = np.linspace(0, min(r.eval_steps[-1] for r in runs), 50)
            curves = np.stack([np.interp(steps, r.eval_steps, r.eval_mean) for r in runs])
            ax.plot(steps, curves.mean(0), label=name)
            ax.fill_between(steps, curves.mean(0) - curves.std(0), curves.mean(0) + curves.std(0), alpha=0.2)
        ax.set(xlabel="training steps", ylabel="evaluation reward", title=self.task)
        ax.legend()
        return ax


def _entries(graphs) -> list[tuple[str, object]]:
    if isinstance(graphs, (LayeredGraph, str)):
        graphs = [graphs]
    if not isinstance(graphs, (list, tuple, dict)):
        raise ConstraintError(f"graphs must be a LayeredGraph, a baseline name, or a list or dict of them, got "
                              f"{type(graphs).__name__}")
    if not graphs:
        raise ConstraintError("graphs is empty: give at least one LayeredGraph or baseline name")
    items = list(graphs.items()) if isinstance(graphs, dict) else [(None, g) for g in graphs]
    out = []
    for name, g in items:
        if isinstance(g, str):
            if g not in BASELINES + SB3_BASELINES:
                raise ConstraintError(f"{g!r} is neither a LayeredGraph nor a baseline "
                                      f"({', '.join(BASELINES + SB3_BASELINES)}); "
                                      "load graphs with LayeredGraph.load or atlas.presets")
            out.append((name or g, g))
        elif isinstance(g, LayeredGraph):
            out.append((name or g.name or f"graph{len(out)}", g))
        else:
            raise ConstraintError(f"cannot score a {type(g).__name__}; pass LayeredGraphs or baseline names")
    names = [n for n, _ in out]
    if len(set(names)) != len(names):
        raise ConstraintError(f"entries need distinct names, got {names}; pass a dict {{name: graph}}")
    return out


def build_policy(entry, obs_dim: int, act_dim: int, snn_options: dict, n_params: int | None):
    if isinstance(entry, LayeredGraph):
        return SNNPolicy.from_graph(entry, obs_dim, act_dim, **{k: v for k, v in snn_options.items() if k != "sb3"})
    return make_baseline(entry, obs_dim, act_dim, n_params=n_params)


def _run_job(job) -> dict:
    entry, policy, task_name, seed, protocol, ars, optimizer, workers, snn_options, result_path, ckpt_path, \
        progress = job
    if policy is None:  # an SB3 baseline
        run = partial(train_sb3, entry, task_name, seed=seed, protocol=protocol, options=snn_options.get("sb3"),
                      checkpoint=ckpt_path)
    else:
        run = partial(train, policy, task_name, seed=seed, protocol=protocol, ars=ars, optimizer=optimizer,
                      workers=workers, checkpoint=ckpt_path, progress=progress)
    try:
        result = run()
    except CheckpointError as exc:
        move_aside(ckpt_path, f"is damaged ({exc.problem})", then="that job restarts")
        result = run()
    write_checked_json(result_path, result.to_dict())
    Path(ckpt_path).unlink(missing_ok=True)
    return result.to_dict()


def _read_cached(path: Path, key: str):
    """The result cached at ``path`` for the job whose configuration hashes to ``key``, or None (none
    there; or damaged, or another job's result copied there: moved aside, and the job runs again)."""
    if not path.exists():
        return None
    try:
        result = TrainResult.from_dict(read_checked_json(path))
    except (ValueError, KeyError, TypeError) as exc:  # DamagedFileError is a ValueError
        move_aside(path, f"(a cached result) is damaged: {exc}", then="that job restarts")
        return None
    if config_hash(result.config) != key:
        move_aside(path, f"(a cached result) holds another job's result (configuration {config_hash(result.config)}, "
                         f"not {key})", then="that job restarts")
        return None
    return result


#: What :func:`score`, :func:`snn.race_scores` and the CLI's training commands declare of their arguments.
SCORE_PARAMETERS = dict(seeds=Seeds(), steps=Interval(Integral, 1, none_ok=True),
                        protocol=InstanceOf(Protocol, "a Protocol", example=Protocol, none_ok=True), ars=ARSOverrides(),
                        optimizer=Options(OPTIMIZERS, "optimizer"), jobs=Interval(Integral, 1),
                        workers=Interval(Integral, 1), backend=Options(JOB_BACKENDS, "job backend"), progress=Boolean(),
                        snn_options=InstanceOf(dict, "a dict of SNNPolicy.from_graph keywords", none_ok=True),
                        baseline_params=Interval(Integral, 1, none_ok=True))


@validate_params(**SCORE_PARAMETERS)
def score(graphs, task: str = "MountainCarContinuous-v0", seeds=10, steps: int | None = None, *,
          protocol: Protocol | None = None, ars=None, optimizer: str = "ars", jobs: int = 1, workers: int = 1,
          backend: str = "processes", cache_dir=None, progress: bool = True, snn_options: dict | None = None,
          baseline_params: int | None = None) -> ScoreTable:
    """Score topologies by reward: train every entry on a task for every seed and tabulate.

    This is the paper's measure of a topology (Wang et al. 2024, Section 4): the reward its
    spiking network reaches under ARS. Every (entry, seed) is one training job (:func:`snn.train`),
    cached in ``cache_dir`` under the hash of its full configuration: its checkpoint is written
    after every iteration and its result once finished, both atomically. Calling again reads
    finished jobs from the cache and resumes unfinished ones from their checkpoints, so nothing is
    lost after a ``kill -9``; a damaged cache file is moved aside (``*.corrupt``) and its job rerun.

    Parameters
    ----------
    graphs : LayeredGraph, str, list or dict
        A :class:`topokit.LayeredGraph` (an SNN policy on it), a baseline name (``linear``,
        ``mlp``, ``lstm``, or the SB3 ``ppo``, ``recurrent-ppo``), or a list or ``{name: entry}``
        dict of them.
    task : str, default 'MountainCarContinuous-v0'
        The task.
    seeds : int or sequence of int, default 10
        A count (seeds 0 .. n-1) or distinct seeds.
    steps : int, optional
        Training steps per job, replacing ``protocol.steps`` (``eval_every`` is capped at it).
    protocol : Protocol, optional
        Budget and evaluation schedule. Default: the paper's (300k steps, 10 episodes every 10k).
    ars : ARSConfig or dict, optional
        One ARS setting for every entry, or a dict of fields overriding each entry's family default
        (:meth:`snn.Task.ars_for`). Default: those family defaults.
    optimizer : {'ars', 'hillclimb'}, default 'ars'
        The optimiser of the ARS entries.
    jobs : int, default 1
        Jobs run at a time with ``backend="processes"`` (worker processes when > 1).
    workers : int, default 1
        Rollout processes per job.
    backend : {'processes', 'ray'}, default 'processes'
        Where the jobs run (:mod:`snn.jobs`; ``ray``: one Ray task per job).
    cache_dir : str or os.PathLike, optional
        Folder of results and checkpoints. Default: ``$SNN_CACHE`` or ``~/.cache/topokit/score``.
    progress : bool, default True
        Show progress bars.
    snn_options : dict, optional
        Keywords of :meth:`SNNPolicy.from_graph`, plus ``"sb3"``: constructor options of the SB3
        baselines.
    baseline_params : int, optional
        The parameter count MLP / LSTM baselines are sized to. Default: the first SNN entry's.

    Returns
    -------
    ScoreTable
        One :class:`~snn.training.TrainResult` per (entry, seed).

    Raises
    ------
    topokit.errors.ConstraintError
        An entry that is neither a LayeredGraph nor a baseline name, entries with the same name,
        no seeds or repeated seeds.
    snn.errors.ScoreError
        Some jobs failed; raised after the others have finished (their results stay cached, so
        calling again retries only the failed ones).

    See Also
    --------
    train : One training run.

    References
    ----------
    .. [1] Wang, Y. et al. (2024). Brain topology improved spiking neural network for efficient
       reinforcement learning of continuous control. Front. Neurosci. 18:1325062, Section 4 and
       Table 1. https://doi.org/10.3389/fnins.2024.1325062

    Examples
    --------
    >>> import tempfile
    >>> from snn import Protocol, score
    >>> from topokit.examples import small_layered
    >>> cache = tempfile.mkdtemp()  # finished jobs are kept here; a rerun reads them back
    >>> protocol = Protocol(eval_every=1000, eval_episodes=2, max_episode_steps=25)
    >>> table = score([small_layered(), "linear"], "MountainCarContinuous-v0", seeds=[0, 1], steps=2000,
    ...               protocol=protocol, cache_dir=cache, progress=False)
    >>> table.names, table.seeds, table.task
    (('small', 'linear'), (0, 1), 'MountainCarContinuous-v0')
    >>> [[run.iterations for run in runs] for runs in table.results]
    [[10, 10], [10, 10]]
    >>> score(["foo"], steps=2000, cache_dir=cache)
    Traceback (most recent call last):
    ...
    topokit.errors.ConstraintError: 'foo' is neither a LayeredGraph nor a baseline (linear, mlp, lstm, ppo,
    recurrent-ppo); load graphs with LayeredGraph.load or atlas.presets
    """
    task_obj = get_task(task)
    prepared = prepare(graphs, task_obj, ars=ars, snn_options=snn_options, baseline_params=baseline_params)
    results = run_planned(prepared, task_obj, {e.name: seeds for e in prepared}, protocol=_protocol(protocol, steps),
                          optimizer=optimizer, jobs=jobs, workers=workers, backend=backend, cache_dir=cache_dir,
                          progress=progress, snn_options=snn_options)
    table = tuple(tuple(results[e.name, s] for s in seeds) for e in prepared)
    return ScoreTable(task=task_obj.name, names=tuple(e.name for e in prepared), seeds=seeds, results=table)


@validate_params(**{k: SCORE_PARAMETERS[k] for k in ("seeds", "steps", "protocol", "ars", "optimizer", "snn_options",
                                                     "baseline_params")})
def configurations(graphs, task, seeds, steps=None, *, protocol=None, ars=None, optimizer="ars", snn_options=None,
                   baseline_params=None) -> dict[tuple[str, int], dict]:
    """Return the configuration of every job a :func:`score` call with these arguments trains.

    What :attr:`TrainResult.config` of each job will be, and what its cache key hashes
    (:func:`snn.training.config_hash`); nothing is trained or read.

    Parameters
    ----------
    graphs, task, seeds, steps, protocol, ars, optimizer, snn_options, baseline_params
        As for :func:`score`.

    Returns
    -------
    dict
        ``{(entry name, seed): configuration}``, each a JSON-ready dict.
    """
    task_obj = get_task(task)
    protocol, snn_options = _protocol(protocol, steps), dict(snn_options or {})
    prepared = prepare(graphs, task_obj, ars=ars, snn_options=snn_options, baseline_params=baseline_params)
    return {(e.name, seed): job_config(e, task_obj, seed, protocol, optimizer, snn_options)
            for e in prepared for seed in seeds}


def job_config(entry, task, seed: int, protocol: Protocol, optimizer: str, snn_options: dict) -> dict:
    """The configuration of one job: a :func:`prepare` ``entry`` on ``task`` with ``seed`` (its cache key's content)."""
    if entry.policy is None:
        return sb3_config(entry.given, task, seed, protocol, snn_options.get("sb3"))
    return run_config(entry.policy, task, seed, protocol, entry.ars, optimizer)


def _protocol(protocol, steps) -> Protocol:
    protocol = protocol or Protocol()
    if steps is None:
        return protocol
    return Protocol(steps=int(steps), eval_every=min(protocol.eval_every, int(steps)),
                    eval_episodes=protocol.eval_episodes, max_episode_steps=protocol.max_episode_steps)


@dataclass(frozen=True)
class Entry:
    """One entry ready to train: its name, what was given (LayeredGraph or baseline name), its policy
    (None for an SB3 baseline) and its ARS configuration."""

    name: str
    given: object
    policy: object
    ars: object


def prepare(graphs, task, *, ars=None, snn_options=None, baseline_params=None) -> tuple[Entry, ...]:
    """Build every entry's policy once (an SNN's includes its readout calibration), for any number of
    :func:`run_planned` calls; arguments as in :func:`score`."""
    task_obj = get_task(task)
    snn_options = dict(snn_options or {})
    obs_dim, act_dim = task_obj.spaces()
    entries = _entries(graphs)
    policies = {name: build_policy(g, obs_dim, act_dim, snn_options, None)
                for name, g in entries if isinstance(g, LayeredGraph)}
    n_params = baseline_params if baseline_params is not None else next(
        (p.n_params for p in policies.values()), None)
    out = []
    for name, entry in entries:
        sb3 = isinstance(entry, str) and entry in SB3_BASELINES
        policy = None if sb3 else (policies[name] if name in policies else
                                   build_policy(entry, obs_dim, act_dim, snn_options, n_params))
        family = None if sb3 else policy.config().get("kind")
        family_ars = task_obj.ars_for(family)
        if not sb3 and not isinstance(ars, ARSConfig):
            task_obj.warn_if_untuned(family, stacklevel=4)
        entry_ars = replace(family_ars, **ars) if isinstance(ars, dict) else (ars or family_ars)
        out.append(Entry(name, entry, policy, entry_ars))
    return tuple(out)


def run_planned(prepared, task, seeds: dict, *, protocol=None, optimizer="ars", jobs=1, workers=1, backend="processes",
                cache_dir=None, progress=True, snn_options=None) -> dict:
    """Train the ``prepared`` entries (:func:`prepare`) on ``seeds[name]`` each (entries not in
    ``seeds`` get none), reading finished jobs from the cache; returns ``{(name, seed): TrainResult}``.
    Arguments as in :func:`score`; a failed job raises :class:`ScoreError` after the others finished."""
    from tqdm.auto import tqdm

    from snn.jobs import run_jobs

    task_obj = get_task(task)
    protocol = protocol or Protocol()
    snn_options = dict(snn_options or {})
    cache = Path(cache_dir) if cache_dir is not None else DEFAULT_CACHE
    cache.mkdir(parents=True, exist_ok=True)
    results, pending = {}, []
    for e in prepared:
        for seed in seeds.get(e.name, ()):
            key = config_hash(job_config(e, task_obj, seed, protocol, optimizer, snn_options))
            result_path, ckpt_path = cache / f"{key}.json", cache / f"{key}.ckpt.npz"
            found = _read_cached(result_path, key)
            if found is not None:
                results[e.name, seed] = found
                continue
            pending.append(((e.name, seed), (e.given, e.policy, task_obj.name, seed, protocol, e.ars, optimizer, workers,
                                             snn_options, str(result_path), str(ckpt_path), progress and jobs == 1)))
    failures = []
    with tqdm(total=len(results) + len(pending), initial=len(results), desc=f"score {task_obj.name}", unit="job",
              disable=not progress) as bar:
        for index, data, error in run_jobs(_run_job, [job for _, job in pending], backend=backend, jobs=jobs,
                                           cpus_per_job=workers):
            name, seed = pending[index][0]
            if error is None:
                results[name, seed] = TrainResult.from_dict(data)
            else:
                failures.append(f"{name} seed {seed}: {error.message}")
            bar.update()
    if failures:
        raise ScoreError(f"{len(failures)} of {len(pending)} jobs failed ({'; '.join(failures[:3])}); the finished "
                         "ones are cached, so rerunning resumes")
    return results
