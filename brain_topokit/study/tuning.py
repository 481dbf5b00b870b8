"""One tuning protocol for every row of Table 1, so that no row wins by being the only one tuned.

Every row (architecture) of a task gets the same :func:`snn.tune` study: the same search space per
optimiser family (:func:`search_space`: ARS's step size, noise, directions and top fraction for the
SNNs and the -ARS baselines; :data:`snn.tuning.SB3_SPACE` widened to hold rl-baselines3-zoo's
entries for MLP-PPO and LSTM-PPO), the same
points tried first (:func:`enqueued`: every ARS family's current default on the task, for every ARS
row alike; rl-baselines3-zoo's entry for PPO), the same number of trials, the paper's budget per
trial (300k steps) and three tuning seeds, 1000-1002, that no report uses. A trial's value is the
mean final reward over its seeds (5 noise-free episodes after training); the mean, not a lower
quantile, because the study reports means and a quantile of three values is their minimum, the
noisiest estimate. On a sparse-reward task the mean of three seeds cannot see a setting that fails
on one seed in three (MountainCar: docs/study/tuning/report_runs/README.md); a plan there takes more
seeds and ``objective="min"``, the worst seed (``topokit study tune --seeds ... --objective min``). Successive halving over seeds (``pruner="halving"``) keeps each trial's second
and third seed only while its mean is in the better half of the trials that got as far, so a trial
costs about 1.75 seeds instead of 3 and a tuning run less than a study.

A plan's best trials are then raced on fresh seeds against each family's default, on every row of the
family, before a default changes (:mod:`brain_topokit.study.confirm`, ``topokit study confirm``).

Records, resumable on any machine (commit them): ``OUT/<task>.db`` (optuna's SQLite storage, one
study per row, named by the row) and ``OUT/<task>/<row>.json`` (every trial's parameters, per-seed
rewards and state, and the best setting), rewritten after every trial.
"""

from __future__ import annotations

import json
import math
from dataclasses import asdict, dataclass
from numbers import Integral, Real
from pathlib import Path

from topokit.errors import ConstraintError
from topokit.validation import Interval, Options, Seeds, validate_params

from brain_topokit.study.grid import PAPER_ARCHITECTURES, check_architecture, resolve, rule
from brain_topokit.study.paper import paper_task
from snn.tasks import Protocol, get_task
from snn.tuning import AGGREGATES

TUNING_SEEDS = (1000, 1001, 1002)
N_TRIALS = 16
#: ARS's choices of N: at most 4 keeps >= 37 updates in 300k steps of 1000-step episodes; where episodes
#: end early (MountainCar at the flag) a plan may offer more (``topokit study tune --directions``)
DIRECTIONS = (2, 4)
#: the ARS noise range per task (rewards of different scales need perturbations of different sizes:
#: MountainCar's sparse reward is only reached by large ones, the Humanoids fall under large ones)
_NOISE = {"MountainCarContinuous": (0.05, 1.0, "log"), "HalfCheetah": (0.01, 0.3, "log"),
          "Humanoid": (0.003, 0.1, "log"), "HumanoidStandup": (0.003, 0.1, "log")}


@dataclass(frozen=True)
class TuningPlan:
    """What every row of a task gets: trials, budget per trial and seed, tuning seeds, final evaluation."""

    n_trials: int = N_TRIALS
    steps: int = 300_000
    seeds: tuple[int, ...] = TUNING_SEEDS
    eval_episodes: int = 5
    objective: str = "mean"       # the trial's value over its seeds: "mean" or "min" (snn.tune's aggregate)
    directions: tuple[int, ...] = DIRECTIONS   # ARS's choices of N
    noise: tuple[float, float] | None = None   # ARS's noise range (log-uniform); None: the task's (_NOISE)

    def protocol(self) -> Protocol:
        """One evaluation, at the end of training (successive halving needs no learning curve)."""
        return Protocol(steps=self.steps, eval_every=self.steps, eval_episodes=self.eval_episodes)


def search_space(task: str, architecture: str, plan: TuningPlan | None = None) -> dict:
    """The search space of ``architecture``'s optimiser family on ``task`` under ``plan`` (default
    :class:`TuningPlan`; the same for every row of the family): for ARS the step size, the noise (the
    plan's range, else the task's), N among the plan's ``directions`` and the top fraction."""
    plan = plan or TuningPlan()
    if rule(architecture) != "ARS":
        return _ppo_space(get_task(task).name)
    noise = (*plan.noise, "log") if plan.noise is not None else _NOISE[paper_task(get_task(task).name)]
    return {"step_size": (0.005, 0.2, "log"), "noise": noise, "n_directions": [int(n) for n in plan.directions],
            "top_fraction": [0.5, 1.0]}


def _ppo_space(task: str) -> dict:
    """:data:`snn.tuning.SB3_SPACE` widened to hold rl-baselines3-zoo's entries of PPO and RecurrentPPO
    on ``task`` (a range stretched to the zoo's value, a zoo choice added), so both can be enqueued."""
    from snn.sb3 import sb3_options
    from snn.tuning import SB3_SPACE

    space = dict(SB3_SPACE)
    for kind in ("ppo", "recurrent-ppo"):
        for name, value in sb3_options(kind, get_task(task)).items():
            spec = space.get(name)
            if isinstance(spec, list) and value not in spec:
                space[name] = sorted([*spec, value])
            elif isinstance(spec, tuple):
                low, high, *log = spec
                space[name] = (min(low, value), max(high, value), *log)
    return space


def enqueued(task: str, architecture: str, plan: TuningPlan | None = None) -> list[dict]:
    """The points every row of the family tries first: for ARS every family's current default on the
    task that lies in the plan's space (the same list for every ARS row), for PPO rl-baselines3-zoo's
    entry (within the space)."""
    from snn.sb3 import sb3_options

    task_ = get_task(task)
    space = search_space(task, architecture, plan)
    if rule(architecture) != "ARS":
        zoo = sb3_options(resolve(architecture), task_)
        return [{k: v for k, v in zoo.items() if k in space}] if zoo else []
    points = []
    for family in (None, *sorted(task_.family_ars)):
        a = task_.ars_for(family)
        point = {"step_size": a.step_size, "noise": a.noise, "n_directions": a.n_directions,
                 "top_fraction": a.top_directions / a.n_directions}
        if point not in points and _inside(point, space):
            points.append(point)
    return points


def _inside(point: dict, space: dict) -> bool:
    """Whether every value of ``point`` is one of its choices or within its ``(low, high[, "log"])`` range."""
    return all(v in space[k] if isinstance(space[k], list) else space[k][0] <= v <= space[k][1]
               for k, v in point.items())


def _policy_kwargs(task: str, architecture: str) -> dict:
    """Fixed options: an MLP or LSTM is sized to NET-46's parameter count on the task, as in the study."""
    from brain_topokit.study.run import reference_params

    entry = resolve(architecture)
    return {"n_params": reference_params(get_task(task).name, 0)} if entry in ("mlp", "lstm") else {}


@validate_params(n_trials=Interval(Integral, 1), steps=Interval(Integral, 1), seeds=Seeds(count_ok=False),
                 objective=Options(tuple(AGGREGATES), "tuning objective"))
def tune_row(task: str, architecture: str, out, *, n_trials: int = N_TRIALS, steps: int = 300_000,
             seeds=TUNING_SEEDS, objective: str = "mean", directions=DIRECTIONS, noise=None, progress: bool = True):
    """Tune one row of Table 1 on one task by the shared protocol (this module's docstring).

    Parameters
    ----------
    task : str
        A gymnasium id of :data:`snn.TASKS`.
    architecture : str
        A study architecture (:func:`brain_topokit.study.grid.check_architecture`).
    out : path-like
        The tuning folder: ``OUT/<task>.db`` and ``OUT/<task>/<architecture>.json``.
    n_trials, steps, seeds, objective, directions, noise
        The plan (:class:`TuningPlan`; ``objective="min"``: the worst seed, for sparse-reward tasks
        where the mean of a few seeds cannot see failures; ``directions``: ARS's choices of N, ``noise``:
        its ``(low, high)`` range, default the task's); compare rows only under the same plan. Resuming a
        study with another plan is refused, naming the difference.

    Returns
    -------
    optuna.study.Study
        The row's study.
    """
    from snn.tuning import tune

    task = get_task(task).name
    check_architecture(architecture)
    plan = TuningPlan(n_trials=int(n_trials), steps=int(steps), seeds=tuple(int(s) for s in seeds), objective=objective,
                      directions=_directions(directions), noise=_noise_range(noise))
    out = Path(out)
    summary = out / task / f"{architecture}.json"
    check_not_shrunk(read_summaries(out).get((task, architecture)), plan.n_trials, task, architecture)
    (out / task).mkdir(parents=True, exist_ok=True)

    def record(study, _trial):
        write_summary(summary, study, plan, task, architecture)

    study = tune(resolve(architecture), task, n_trials=plan.n_trials, steps=plan.steps, seeds=plan.seeds,
                 space=search_space(task, architecture, plan), storage=f"sqlite:///{out / (task + '.db')}",
                 study_name=architecture, policy_kwargs=_policy_kwargs(task, architecture),
                 protocol=plan.protocol(), pruner="halving", aggregate=plan.objective,
                 enqueue=enqueued(task, architecture, plan),
                 progress=progress, callback=record)
    write_summary(summary, study, plan, task, architecture)
    return study


def check_not_shrunk(summary: dict | None, n_trials: int, task: str, architecture: str) -> None:
    """Refuse a plan of fewer trials than the row's stored one: its summary would judge the row on its first
    ``n_trials`` only, unlike its siblings (a plan may grow: more trials for every row)."""
    planned = (summary or {}).get("plan", {}).get("n_trials", 0)
    if n_trials < planned:
        raise ConstraintError(f"{task} {architecture}: its plan has {planned} trials ({summary['n_finished']} "
                              f"finished); a plan of {n_trials} would judge it on its first {n_trials} only: give "
                              f"n_trials (--trials) >= {planned}, or another folder (--out)")


def _directions(directions) -> tuple[int, ...]:
    values = tuple(directions)
    if not values or any(not isinstance(n, Integral) or isinstance(n, bool) or n < 1 for n in values) \
            or len(set(values)) < len(values):
        raise ConstraintError(f"directions={list(values)}: give distinct integers >= 1, ARS's choices of N "
                              f"(default {list(DIRECTIONS)})")
    return tuple(sorted(int(n) for n in values))


def _noise_range(noise) -> tuple[float, float] | None:
    if noise is None:
        return None
    values = tuple(noise)
    if len(values) != 2 or not all(isinstance(v, Real) and math.isfinite(v) for v in values) \
            or not 0 < values[0] < values[1]:
        raise ConstraintError(f"noise={list(values)}: give (low, high) with 0 < low < high, ARS's noise range "
                              "(or None: the task's)")
    return float(values[0]), float(values[1])


def write_summary(path: Path, study, plan: TuningPlan, task: str, architecture: str) -> None:
    """``path``: the row's trials as JSON (text beside the SQLite file, so a diff shows what a run added).

    The plan's trials are its first ``plan.n_trials`` finished ones by trial number; trials beyond
    them (two processes tuning one row at once can finish a few more) are listed in ``beyond_plan``
    and take no part in the best trial, so every row is judged on the same number of trials."""
    from topokit.files import write_text_atomic

    finished = plan_trials(study, plan.n_trials)
    beyond = plan_trials(study, len(study.trials))[len(finished):]
    complete = [t for t in finished if t.state.name == "COMPLETE"]
    best = max(complete, key=lambda t: t.value) if complete else None
    data = {"task": task, "architecture": architecture, "plan": asdict(plan), "study": study.study_name,
            "space": study.user_attrs.get("setting", {}).get("space"),
            "n_finished": len(finished), "n_pruned": len(finished) - len(complete),
            "seeds_run": sum(sum(f"seed{s}" in t.user_attrs for s in plan.seeds) for t in finished),
            "best": None if best is None else {"trial": best.number, "value": best.value, "params": best.params,
                                               **{k: best.user_attrs[k] for k in ("ars", "options") if k in best.user_attrs}},
            "trials": [{"number": t.number, "state": t.state.name, "value": t.value, "params": t.params,
                        "seed_values": {str(s): t.user_attrs[f"seed{s}"] for s in plan.seeds if f"seed{s}" in t.user_attrs},
                        "wall_s": (t.datetime_complete - t.datetime_start).total_seconds()
                        if t.datetime_complete and t.datetime_start else None,   # a retry's own time
                        **({"retry_of": t.system_attrs["retry_history"]} if "retry_history" in t.system_attrs else {})}
                       for t in finished],
            **({"beyond_plan": [t.number for t in beyond]} if beyond else {})}
    write_text_atomic(path, json.dumps(data, indent=1) + "\n")


def plan_trials(study, n_trials: int) -> list:
    """The plan's trials: the study's first ``n_trials`` finished (complete or pruned) ones by trial number."""
    finished = sorted((t for t in study.trials if t.state.name in ("COMPLETE", "PRUNED")), key=lambda t: t.number)
    return finished[:n_trials]


def read_summaries(out) -> dict[tuple[str, str], dict]:
    """Every row summary under ``out``: ``{(task, architecture): summary}``."""
    return {(p.parent.name, p.stem): json.loads(p.read_text()) for p in sorted(Path(out).glob("*/*.json"))}


def trial_seconds(summaries: dict, task: str, architecture: str) -> tuple[float, str] | None:
    """(median wall seconds of a finished trial, whose): of the row's own trials in ``summaries``
    (:func:`read_summaries`), else of every row of the task, else None (no trial has finished)."""
    import statistics

    def walls(rows):
        return [t["wall_s"] for key in rows for t in summaries[key]["trials"] if t.get("wall_s") is not None]

    own = walls([(task, architecture)] if (task, architecture) in summaries else [])
    if own:
        return statistics.median(own), f"{architecture}'s"
    siblings = walls([key for key in summaries if key[0] == task])
    return (statistics.median(siblings), f"{task}'s rows'") if siblings else None


def setting_text(setting: dict) -> str:
    """``"k=v, ..."`` of a setting's fields, sorted, floats to 4 significant digits (the reports' tables)."""
    return ", ".join(f"{k}={v:.4g}" if isinstance(v, float) else f"{k}={v}" for k, v in sorted(setting.items()))


def fairness_markdown(out) -> str:
    """The "Tuning fairness" section: per task and row, the plan, trials finished (and their distinct
    settings) and pruned, seeds run, and the best setting with its mean over the tuning seeds (from the records in ``out``)."""
    import pandas as pd

    from brain_topokit.markdown import markdown_table

    rows = []
    summaries = read_summaries(out)
    for (task, architecture), s in summaries.items():
        best = s["best"] or {}
        setting = best.get("ars") or best.get("options") or {}
        rows.append({"task": task, "row": architecture, "family": "ARS" if rule(architecture) == "ARS" else "PPO",
                     "trials": s["n_finished"], "of": s["plan"]["n_trials"],
                     "distinct": len({json.dumps(t["params"], sort_keys=True) for t in s["trials"]}), "pruned": s["n_pruned"],
                     "pruned_fraction": round(s["n_pruned"] / max(s["n_finished"], 1), 2),
                     "seeds_run": s["seeds_run"], "steps_per_trial_seed": s["plan"]["steps"],
                     "tuning_seeds": " ".join(map(str, s["plan"]["seeds"])), "objective": s["plan"].get("objective", "mean"),
                     "best_trial": best.get("trial"), "best_mean": None if not best else round(best["value"], 2),
                     "best_setting": setting_text(setting)})
    if not rows:
        return "No row has been tuned by the shared protocol yet (`topokit study tune`)."
    frame = pd.DataFrame(rows)
    untuned = {task: [a for a in PAPER_ARCHITECTURES if a not in set(frame[frame.task == task].row)]
               for task in sorted(set(frame.task))}
    missing = "; ".join(f"{task}: {', '.join(rows)}" for task, rows in untuned.items() if rows)
    beyond = "; ".join(f"{task} {a}: trials {', '.join(map(str, s['beyond_plan']))}"
                       for (task, a), s in summaries.items() if s.get("beyond_plan"))
    return ("Every row of a task is tuned by one protocol (`topokit study tune`, `brain_topokit.study.tuning`): "
            "the same search space per optimiser family, the same first points, the same number of trials, the "
            "budget per trial and seed below, on tuning seeds no table reports; value = the plan's objective (the mean, "
            "or `min`: the worst seed) of the final rewards of the seeds a trial ran (5 noise-free episodes after "
            "training); successive halving over seeds prunes a "
            "trial whose value is not in the better half at its rung. A row with fewer trials than `of` is still "
            "being tuned: compare rows only at the same count. `distinct`: the trials' distinct settings; a trial that "
            "repeats a finished one's setting takes its result and trains nothing (before `snn.trial_sampler` seeded "
            "each trial by its number, two processes that opened a study at the same trial count proposed the same "
            "points).\n\n" + markdown_table(frame)
            + (f"\n\nRows of Table 1 this plan has not started (they train their family defaults, see Settings per row): {missing}."
               if missing else "")
            + (f"\n\nFinished beyond a plan (two processes tuned the row at once; not counted, not in the best trial): {beyond}."
               if beyond else "")
            + ("\n\nReport runs of tuned settings on the report's seeds, with what they showed: "
               f"`{Path(out) / 'report_runs' / 'README.md'}`." if (Path(out) / "report_runs" / "README.md").exists() else ""))


def tuned_settings(out) -> dict[tuple[str, str], dict]:
    """``{(task, architecture): ARSConfig fields}``: the best setting of every ARS row whose study in
    ``out`` has all the trials of its plan (a row still being tuned is left out, so rows are compared
    only after the same number of trials). PPO rows are not returned (their options go elsewhere)."""
    return {key: s["best"]["ars"] for key, s in read_summaries(out).items()
            if rule(key[1]) == "ARS" and s["best"] and s["n_finished"] >= s["plan"]["n_trials"]}
