"""The confirmation stage of a tuning plan: a policy family's default is picked on seeds that chose none
of its candidates (issue 31: tuning fairness).

A plan (:mod:`brain_topokit.study.tuning`) ranks a row's trials by their mean over three tuning seeds,
most of them pruned after one; its best of 16 is partly the luck of those seeds (a winner's curse: on
HalfCheetah the rows' best trials scored 100-600 lower on the report's seeds,
:mod:`brain_topokit.study.carry_over`). This stage trains a few candidates again and decides from
those runs only:

- candidates (:func:`candidates`): the family's current default (the *incumbent*), then the best
  complete trials of the family's rows, round robin by rank (each row's best, then each row's second,
  ...), distinct settings, up to ``n_challengers`` of them, so a family of one row and a family of
  four get as many challengers;
- every candidate trains on every row of the family (a default is judged on all the topologies it will
  be the default of, not only on the one that found it), one confirmation seed at a time (default
  1100-1102: at least 1000, none of the plan's, never reported), with the plan's budget and final
  evaluation;
- racing, successive halving over seeds (Jamieson & Talwalkar 2016): after each seed but the last the
  better half of the candidates by their score so far go on (at least two), and the incumbent always
  does, so the last seed compares the leader with the setting it would replace;
- a candidate's score (``weighting``): ``"kinds"`` (the default), the mean over the kinds of topology among
  the rows (:func:`~brain_topokit.study.grid.topology_kind`: brain-derived, random) of each kind's mean,
  so that a family of three brain rows and one random row does not pick the setting its brain rows like
  best, and the brain-vs-random comparison of Table 1 is not decided by the default; ``"rows"``, the mean
  over every (row, seed) run (the same for rows of one kind, e.g. ``mlp``);
- the winner: the best score after the last seed; beside it its paired difference
  to the incumbent over the same (row, seed) runs, with a 95% t interval and the t-test's p. Its
  setting becomes the family's default in :mod:`snn.tasks` (by hand, with the summary as provenance);
  once it is, the stage returns that race as it is instead of racing again around the new default.

Records: study job records under ``OUT/confirm/jobs`` (one :class:`~brain_topokit.study.grid.Grid` per
candidate and seed; the grid's fingerprint holds the setting), so the stage resumes on any machine and never
retrains a run; a rung's runs share one pool of ``jobs`` worker processes; the race is recomputed from the
records. ``OUT/confirm/<task>/<family>.json`` is its summary (:func:`confirm_family`;
``<family>-kinds.json`` for a race weighted by kind over rows of several kinds); a race of other seeds,
rows or challengers than a stored summary's is refused, since it would overwrite it.
"""

from __future__ import annotations

import json
import math
from collections import Counter
from dataclasses import asdict, dataclass
from numbers import Integral
from pathlib import Path

from topokit.errors import ConstraintError
from topokit.validation import Interval, Seeds, check_choice, validate_params

from brain_topokit.study.grid import Grid, check_architecture, policy_family, rule, topology_kind
from brain_topokit.study.tuning import TuningPlan, plan_trials, read_summaries, setting_text
from snn.tasks import TASKS, ARSConfig, get_task

CONFIRM_SEEDS = (1100, 1101, 1102)
N_CHALLENGERS = 4
#: how a candidate's runs make its score (this module's docstring); the first is the default
WEIGHTINGS = ("kinds", "rows")
#: seeds below this are the study's report seeds (0-9): a confirmation seed never is one
FIRST_TUNING_SEED = 1000


@dataclass(frozen=True)
class Candidate:
    """A setting in the race: its ARSConfig fields and where it comes from (``default`` or ``<row> trial <k>``)."""

    ars: tuple[tuple[str, float], ...]
    source: str

    @property
    def config(self) -> ARSConfig:
        return ARSConfig(**dict(self.ars))


def _fields(config: ARSConfig) -> tuple[tuple[str, float], ...]:
    return tuple(asdict(config).items())


def candidates(out, task: str, rows, n_challengers: int = N_CHALLENGERS) -> list[Candidate]:
    """The incumbent (the family's current default on ``task``) and up to ``n_challengers`` distinct best
    complete trials of ``rows``' plans in ``out``, round robin by rank, rows in the given order."""
    import optuna

    task = get_task(task).name
    family = policy_family(rows[0])
    chosen = [Candidate(_fields(get_task(task).ars_for(family)), "default")]
    storage = f"sqlite:///{Path(out) / (task + '.db')}"
    summaries = read_summaries(out)
    ranked = []
    for row in rows:
        study = optuna.load_study(study_name=row, storage=storage)
        trials = [t for t in plan_trials(study, summaries[task, row]["plan"]["n_trials"]) if t.state.name == "COMPLETE"]
        ranked.append([(row, t) for t in sorted(trials, key=lambda t: (-t.value, t.number))])
    challengers = 0
    for rank in range(max(map(len, ranked), default=0)):
        for row, trial in (r[rank] for r in ranked if rank < len(r)):
            setting = _fields(ARSConfig(**trial.user_attrs["ars"]))
            if challengers < n_challengers and setting not in {c.ars for c in chosen}:
                chosen.append(Candidate(setting, f"{row} trial {trial.number}"))
                challengers += 1
    return chosen


def survivors(alive: list[int], scores: dict[int, float], incumbent: int = 0) -> list[int]:
    """The candidates that go on after a rung: the better half of ``alive`` by score (at least two; ties to
    the earlier candidate) and the ``incumbent``, in candidate order."""
    keep = max(2, math.ceil(len(alive) / 2))
    best = sorted(alive, key=lambda i: (-scores[i], i))[:keep]
    return sorted(set(best) | ({incumbent} & set(alive)))


def _check(task: str, rows, seeds, out) -> dict:
    """The rows' common plan, refusing rows of several families, PPO rows, unfinished plans, other plans
    and seeds that are report seeds or the plan's own."""
    rows = list(rows)
    if not rows:
        raise ConstraintError("rows is empty: give the ARS rows of one policy family, e.g. ['NET-46', 'NET-Rand']")
    for row in rows:
        check_architecture(row)
        if rule(row) != "ARS":
            raise ConstraintError(f"rows: {row} is trained by {rule(row)}, not ARS; the confirmation stage races ARS "
                                  "settings (give the ARS rows of one family)")
    families = {row: policy_family(row) for row in rows}
    if len(set(families.values())) > 1:
        raise ConstraintError(f"rows are of several policy families ({families}); confirm one family at a time")
    summaries = read_summaries(out)
    plans = {}
    for row in rows:
        s = summaries.get((task, row))
        if s is None or s["n_finished"] < s["plan"]["n_trials"]:
            done = 0 if s is None else s["n_finished"]
            raise ConstraintError(f"{row}'s tuning plan on {task} in {out} has {done} finished trials, not all of its "
                                  f"plan; finish it first: topokit study tune --tasks {task} --architectures {row} "
                                  f"--out {out}")
        plans[row] = asdict(TuningPlan(**s["plan"]))   # a summary from before a plan field existed has its default
    if len({json.dumps(p, sort_keys=True) for p in plans.values()}) > 1:
        raise ConstraintError(f"the rows were tuned by different plans ({plans}); confirm only rows of one plan")
    plan = next(iter(plans.values()))
    low = [s for s in seeds if s < FIRST_TUNING_SEED]
    if low:
        raise ConstraintError(f"seeds {low} are below {FIRST_TUNING_SEED}, the study's report seeds; give seeds "
                              f">= {FIRST_TUNING_SEED} that the plan did not use, e.g. {list(CONFIRM_SEEDS)}")
    shared = sorted(set(seeds) & set(plan["seeds"]))
    if shared:
        raise ConstraintError(f"seeds {shared} are the plan's tuning seeds, which chose the candidates; give other "
                              f"seeds, e.g. {list(CONFIRM_SEEDS)}")
    return plan


@validate_params(seeds=Seeds(count_ok=False), n_challengers=Interval(Integral, 1), jobs=Interval(Integral, 1))
def confirm_family(task: str, rows, out, *, seeds=CONFIRM_SEEDS, n_challengers: int = N_CHALLENGERS, jobs: int = 1,
                   weighting: str = WEIGHTINGS[0], progress: bool = True, runner=None) -> dict:
    """Race the candidates of one policy family on ``task`` (this module's docstring) and write its summary.

    Parameters
    ----------
    task : str
        A gymnasium id of :data:`snn.TASKS`.
    rows : sequence of str
        The ARS rows of one policy family (``snn``: NET-31/46/49, NET-Rand; ``mlp``: MLP-ARS; ...), each
        with a finished plan in ``out``.
    out : path-like
        The plan's folder (``topokit study tune --out``); the stage writes ``OUT/confirm``.
    seeds : sequence of int, default (1100, 1101, 1102)
        Confirmation seeds, one rung each: >= 1000 and none of the plan's.
    n_challengers : int, default 4
        Trials raced against the incumbent.
    jobs : int, default 1
        Jobs at a time: a rung's runs (every candidate alive on every row) share one pool of worker
        processes (:func:`brain_topokit.study.run.run_studies`).
    weighting : {"kinds", "rows"}, default "kinds"
        A candidate's score: the mean over kinds of topology of each kind's mean, or over every run
        (:func:`score`).
    runner : callable, optional
        :func:`~brain_topokit.study.run.run_studies`'s job runner (tests).

    Returns
    -------
    dict
        The summary written to :func:`summary_path`: ``weighting`` (``"rows"`` for rows of one kind),
        ``candidates`` (source, setting, seeds raced, per-row means, mean over runs, score), ``winner`` (its
        index) and ``versus_default`` (the winner minus the incumbent over their common runs: ``difference``,
        ``ci_low``, ``ci_high``, ``p``, ``n``).
    """
    from topokit.files import write_text_atomic

    from brain_topokit.study.run import run_studies

    task = get_task(task).name
    rows = list(rows)
    seeds = [int(s) for s in seeds]
    plan = TuningPlan(**_check(task, rows, seeds, out))
    family = policy_family(rows[0])
    weighting = effective_weighting(rows, weighting)
    path = summary_path(out, task, rows, weighting)
    decided = _decided(path, rows, seeds, n_challengers, _fields(get_task(task).ars_for(family)))
    if decided is not None:
        return decided
    _refuse_overwriting(path, rows, seeds, n_challengers)
    cands = candidates(out, task, rows, n_challengers)
    finals: dict[tuple[int, str, int], float] = {}
    alive = list(range(len(cands)))
    reached = {}
    for rung, seed in enumerate(seeds):
        grids = [Grid(tuple(rows), (task,), (seed,), plan.protocol(), ars=cands[i].ars) for i in alive]
        runs = run_studies(grids, Path(out) / "confirm", jobs=jobs, progress=progress, runner=runner)
        failed = [r for run in runs for r in run.failed]
        if failed:
            raise ConstraintError(f"{len(failed)} confirmation job(s) failed ({failed[0].job.label}: "
                                  f"{failed[0].error}); run the stage again to retry them")
        for i, run in zip(alive, runs):
            finals.update({(i, r.job.architecture, seed): float(r.result.final_mean) for r in run.records})
            reached[i] = rung + 1
        if progress:
            print(f"{task} {family}: seed {seed} done for {', '.join(cands[i].source for i in alive)}")
        if rung < len(seeds) - 1:
            alive = survivors(alive, {i: score(finals, i, rows, weighting) for i in alive})
    scores = {i: score(finals, i, rows, weighting) for i in range(len(cands))}
    winner = min(alive, key=lambda i: (-scores[i], i))
    summary = {"task": task, "family": family, "rows": rows, "seeds": seeds, "n_challengers": n_challengers,
               "weighting": weighting, "plan": {"steps": plan.steps, "eval_episodes": plan.eval_episodes},
               "candidates": [{"source": c.source, "ars": dict(c.ars), "seeds_raced": reached[i],
                               "row_means": {row: _mean(finals, i, [row]) for row in rows},
                               "mean": _mean(finals, i, rows), "score": scores[i]}
                              for i, c in enumerate(cands)],
               "winner": winner, "versus_default": _paired(finals, winner, 0)}
    path.parent.mkdir(parents=True, exist_ok=True)
    write_text_atomic(path, json.dumps(summary, indent=1) + "\n")
    return summary


def race_line(task: str, rows, out, *, seeds=CONFIRM_SEEDS, n_challengers: int = N_CHALLENGERS,
              weighting: str = WEIGHTINGS[0]) -> str:
    """What :func:`confirm_family` would do, in one line, before it runs: the race's candidates, the most
    jobs its halving can run (rung sizes at their largest: the better half, at least two, plus the
    incumbent), those with a record in ``OUT/confirm``, and the core-hours of the rest at the plan's
    wall time per seed (its trials' total over their seeds run)."""
    from brain_topokit.study.run import current_records

    task = get_task(task).name
    rows, seeds = list(rows), [int(s) for s in seeds]
    plan = TuningPlan(**_check(task, rows, seeds, out))
    family = policy_family(rows[0])
    weighting = effective_weighting(rows, weighting)
    head = f"{task} {family}" + (" (weighted by kind)" if weighting == "kinds" else "")
    stored = _decided(summary_path(out, task, rows, weighting), rows, seeds, n_challengers,
                      _fields(get_task(task).ars_for(family)))
    if stored is not None:
        return f"{head}: decided, the default is its winner ({stored['candidates'][stored['winner']]['source']})"
    cands = candidates(out, task, rows, n_challengers)
    sizes = [len(cands)]
    for _ in seeds[1:]:
        sizes.append(min(sizes[-1], max(2, math.ceil(sizes[-1] / 2)) + 1))
    done = sum(len(current_records(Grid(tuple(rows), (task,), (seed,), plan.protocol(), ars=c.ars),
                                   Path(out) / "confirm")[0]) for c in cands for seed in seeds)
    most = len(rows) * sum(sizes)
    summaries = read_summaries(out)
    trials = [t for row in rows for t in summaries[task, row]["trials"] if t.get("wall_s") is not None]
    per_seed = sum(t["wall_s"] for t in trials) / max(1, sum(len(t["seed_values"]) for t in trials))
    left = max(0, most - done)
    return (f"{head}: {len(cands)} candidates x {len(rows)} rows, seeds {' '.join(map(str, seeds))} by halving "
            f"({' + '.join(map(str, sizes))} candidates a seed at most): at most {most} jobs, {done} with a record; "
            f"the other {left} take at most about {left * per_seed / 3600:.1f} core-hours at the plan's "
            f"{per_seed / 60:.0f} min a seed")


def _decided(path: Path, rows, seeds, n_challengers: int, default) -> dict | None:
    """The stored race at ``path`` if it was run with these rows, seeds and challengers and its winner is the
    family's default now (kept, or adopted in ``snn.tasks``): that race is the default's provenance, so it is
    returned as it is, not rerun with the new default as its incumbent."""
    if not path.exists():
        return None
    stored = json.loads(path.read_text())
    same = stored["rows"] == list(rows) and stored["seeds"] == list(seeds) and stored["n_challengers"] == n_challengers
    return stored if same and stored["candidates"][stored["winner"]]["ars"] == dict(default) else None


def _refuse_overwriting(path: Path, rows, seeds, n_challengers: int) -> None:
    """Refuse a race whose summary would replace, at ``path``, that of a race of other rows, seeds or
    challengers (a default's provenance, perhaps): nothing a race decided is lost."""
    if not path.exists():
        return
    stored = json.loads(path.read_text())
    for what, there, here in (("seeds", stored["seeds"], list(seeds)), ("rows", stored["rows"], list(rows)),
                              ("challengers", stored["n_challengers"], n_challengers)):
        if there != here:
            raise ConstraintError(f"{path} holds a race of other {what} ({there} there, {here} here), which this race "
                                  "would overwrite: move that summary aside first (it may be a default's provenance), "
                                  f"or race with its {what}")


def effective_weighting(rows, weighting: str) -> str:
    """``weighting`` (one of :data:`WEIGHTINGS`), or ``"rows"`` where every kind of topology among the rows
    (:func:`~brain_topokit.study.grid.topology_kind`) has as many rows (one kind, or NET-46 and NET-Rand), for
    which the two weigh every run alike."""
    check_choice("weighting", weighting, WEIGHTINGS)
    return weighting if len(set(Counter(topology_kind(row) for row in rows).values())) > 1 else "rows"


def summary_path(out, task: str, rows, weighting: str) -> Path:
    """Where the race of ``rows`` (one family) on ``task`` keeps its summary: ``OUT/confirm/<task>/<family>.json``,
    ``<family>-kinds.json`` for a race weighted by kind (:func:`effective_weighting`)."""
    suffix = "-kinds" if effective_weighting(rows, weighting) == "kinds" else ""
    return Path(out) / "confirm" / get_task(task).name / f"{policy_family(rows[0])}{suffix}.json"


def score(finals: dict, candidate: int, rows, weighting: str) -> float:
    """A candidate's score over its runs ``finals[candidate, row, seed]``: ``"rows"``, their mean;
    ``"kinds"``, the mean over the kinds of topology among ``rows`` of the mean of that kind's runs."""
    if effective_weighting(rows, weighting) == "rows":
        return _mean(finals, candidate, rows)
    kinds = _by_kind(rows)
    return sum(_mean(finals, candidate, group) for group in kinds.values()) / len(kinds)


def _by_kind(rows) -> dict[str | None, list[str]]:
    """``rows`` grouped by kind of topology (:func:`~brain_topokit.study.grid.topology_kind`), in order."""
    kinds: dict[str | None, list[str]] = {}
    for row in rows:
        kinds.setdefault(topology_kind(row), []).append(row)
    return kinds


def row_picks(summary: dict) -> dict[str, int]:
    """Each row's own pick from a race (a summary of :func:`confirm_family`): among the candidates raced on
    every seed, the one with the best mean on that row (ties: the earlier candidate, the incumbent first).

    The family's winner is the pick of a row unless the row prefers another finalist. A pick is made on
    the race's seeds and so is optimistic there: its reward is for the report's seeds to tell
    (``topokit study paper --tuned DIR --tuned-by race``). Every row picks among the same finalists,
    which the family's score chose."""
    last = len(summary["seeds"])
    finalists = [i for i, c in enumerate(summary["candidates"]) if c["seeds_raced"] == last]
    return {row: min(finalists, key=lambda i: (-summary["candidates"][i]["row_means"][row], i))
            for row in summary["rows"]}


def race_picks(out) -> dict[tuple[str, str], dict]:
    """``{(task, row): ARSConfig fields}``: every raced row's pick (:func:`row_picks`) from the race in
    ``out`` that decided its family's default in :mod:`snn.tasks` now (the race by kind where there are
    both, as for an SNN family whose race by row is kept beside it); rows of a race whose winner is no
    longer the default are left out (they train their family default)."""
    decided: dict[tuple[str, str], dict] = {}
    for (task, stem), s in read_confirmations(out).items():
        if s["candidates"][s["winner"]]["ars"] != dict(_fields(get_task(task).ars_for(s["family"]))):
            continue
        key = (task, s["family"])
        if key not in decided or stem.endswith("-kinds"):
            decided[key] = s
    return {(s["task"], row): dict(s["candidates"][i]["ars"]) for s in decided.values()
            for row, i in row_picks(s).items()}


def _kind_gap(row_means: dict) -> float | str:
    """The mean of the brain rows' means minus that of the random rows' ("" unless both kinds are there)."""
    kinds = _by_kind(row_means)
    if "brain" not in kinds or "random" not in kinds:
        return ""
    brain, random = ([row_means[row] for row in kinds[k]] for k in ("brain", "random"))
    return round(sum(brain) / len(brain) - sum(random) / len(random), 2)


def _mean(finals: dict, candidate: int, rows) -> float:
    values = [v for (i, r, _), v in finals.items() if i == candidate and r in rows]
    return sum(values) / len(values)


def _paired(finals: dict, a: int, b: int) -> dict:
    """Candidate ``a`` minus ``b`` over their common (row, seed) runs: mean, 95% t interval, t-test p."""
    import numpy as np
    from scipy import stats

    keys = sorted({(r, s) for (i, r, s) in finals if i == a} & {(r, s) for (i, r, s) in finals if i == b})
    d = np.array([finals[a, r, s] - finals[b, r, s] for r, s in keys])
    if a == b or len(d) < 2 or np.all(d == d[0]):
        return {"difference": float(d.mean()) if len(d) else 0.0, "ci_low": None, "ci_high": None, "p": None, "n": len(d)}
    low, high = stats.t.interval(0.95, len(d) - 1, loc=d.mean(), scale=stats.sem(d))
    return {"difference": float(d.mean()), "ci_low": float(low), "ci_high": float(high),
            "p": float(stats.ttest_1samp(d, 0.0).pvalue), "n": len(d)}


def read_confirmations(out) -> dict[tuple[str, str], dict]:
    """Every confirmation summary under ``out``: ``{(task, file stem): summary}`` (the stem: the family,
    ``<family>-kinds`` for a race weighted by kind)."""
    return {(p.parent.name, p.stem): json.loads(p.read_text()) for p in sorted(Path(out, "confirm").glob("*/*.json"))
            if p.parent.name in TASKS}   # not OUT/confirm/cache


def confirm_markdown(out) -> str:
    """The confirmation stage's section of the tuning-fairness report: per task and family, every
    candidate's mean on the confirmation seeds and the winner against the default ("" if none ran)."""
    import pandas as pd

    from brain_topokit.markdown import markdown_table

    rows = []
    for task, s in ((task, s) for (task, _), s in read_confirmations(out).items()):
        vs, weighting = s["versus_default"], s.get("weighting", "rows")   # a summary from before weighting: rows
        picks = row_picks(s)
        for i, c in enumerate(s["candidates"]):
            won = i == s["winner"]
            rows.append({"task": task, "family": s["family"], "weighting": weighting, "candidate": c["source"],
                         "seeds_raced": c["seeds_raced"], "runs": c["seeds_raced"] * len(s["rows"]),
                         "mean": round(c["mean"], 2), "score": round(c.get("score", c["mean"]), 2),
                         "setting": setting_text(c["ars"]),
                         "winner": "yes" if won else "",
                         "picked_by": ", ".join(row for row in s["rows"] if picks[row] == i),
                         "brain_minus_random": _kind_gap(c["row_means"]),
                         "winner_minus_default": (f"{vs['difference']:.2f}" + (
                             f" ({vs['ci_low']:.2f} to {vs['ci_high']:.2f}, p {vs['p']:.2g}, n {vs['n']})"
                             if vs["p"] is not None else "")) if won and i != 0 else ""})
    if not rows:
        return ""
    return ("**Confirmation stage** (`topokit study confirm`, `brain_topokit.study.confirm`): each family's default "
            "and its best trials (round robin over its rows) trained again on every row of the family, on seeds that "
            "chose none of them, racing by successive halving over seeds (the default always goes on); the winner is "
            "the best score after the last seed, beside its paired difference to the default (95% t interval). `mean`: "
            "over every (row, seed) run; `score`: what the race ranks by, that mean (weighting `rows`) or the mean over "
            "the kinds of topology among the rows, brain-derived and random, of each kind's mean (weighting `kinds`, "
            "so that a family of three brain rows and one random row does not pick what its brain rows like best). "
            "`picked_by`: the rows whose own pick it is, the finalist with the best mean on that row "
            "(`topokit study paper --tuned DIR --tuned-by race` trains each row at its pick). `brain_minus_random`: "
            "the brain rows' mean minus the random rows' at that setting, on the seeds it was raced (how much the "
            "brain-vs-random comparison depends on the shared setting).\n\n"
            + markdown_table(pd.DataFrame(rows)))
