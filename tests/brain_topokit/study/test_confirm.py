"""brain_topokit.study.confirm: the candidates (incumbent first, round robin by rank, distinct), the race
(successive halving over seeds, the incumbent kept) against hand-worked cases, resuming without
retraining, and the refusals."""

import json
import shutil
from dataclasses import asdict, replace

import numpy as np
import pytest

optuna = pytest.importorskip("optuna")

from topokit.errors import ConstraintError, UnknownNameError

from brain_topokit.study.confirm import (
    candidates,
    confirm_family,
    confirm_markdown,
    race_line,
    race_picks,
    read_confirmations,
    row_picks,
    survivors,
)
from brain_topokit.study.tuning import TuningPlan, write_summary
from snn import tasks
from snn.tasks import ARSConfig, get_task
from tests.support.study_fakes import fake_result

TASK = "MountainCarContinuous-v0"
PLAN = TuningPlan(n_trials=4, steps=8000, seeds=(1000, 1001, 1002))


def _ars(step_size, noise=0.3, n=4, b=2):
    return asdict(ARSConfig(n, b, step_size, noise))


def _plan(out, row, trials):
    """A finished plan of ``row`` in ``out``: ``trials`` is a list of (state, value, step_size)."""
    space = {"step_size": optuna.distributions.FloatDistribution(0.001, 1.0, log=True)}
    study = optuna.create_study(storage=f"sqlite:///{out / (TASK + '.db')}", study_name=row, direction="maximize")
    for state, value, step in trials:
        study.add_trial(optuna.trial.create_trial(
            params={"step_size": step}, distributions=space, value=value if state == "COMPLETE" else None,
            state=getattr(optuna.trial.TrialState, state), user_attrs={"ars": _ars(step)},
            intermediate_values={} if state == "COMPLETE" else {1: value}))
    (out / TASK).mkdir(exist_ok=True)
    write_summary(out / TASK / f"{row}.json", study, PLAN, TASK, row)
    if row == "NET-Rand":   # a summary written before the plan had an objective: the same plan (the mean)
        path = out / TASK / f"{row}.json"
        data = json.loads(path.read_text())
        del data["plan"]["objective"]
        path.write_text(json.dumps(data))


@pytest.fixture
def plans(tmp_path, monkeypatch):
    # the hand-worked cases race against this incumbent, whatever snn.tasks ships: the task's one default
    monkeypatch.setitem(tasks.TASKS, TASK, replace(tasks.TASKS[TASK], ars=ARSConfig(4, 2, 0.02, 0.3), family_ars={}))
    # NET-46's ranking: 0.05 (90), 0.04 (80), pruned 0.9; NET-Rand's: 0.06 (70), 0.05 (60, NET-46's best again)
    _plan(tmp_path, "NET-46", [("COMPLETE", 80.0, 0.04), ("COMPLETE", 90.0, 0.05), ("PRUNED", 99.0, 0.9),
                               ("COMPLETE", 10.0, 0.01)])
    _plan(tmp_path, "NET-Rand", [("COMPLETE", 60.0, 0.05), ("COMPLETE", 70.0, 0.06), ("COMPLETE", 5.0, 0.02),
                                 ("COMPLETE", 1.0, 0.03)])
    return tmp_path


def test_candidates_are_the_default_then_each_rows_best_round_robin_distinct(plans):
    found = candidates(plans, TASK, ["NET-46", "NET-Rand"], n_challengers=4)
    # rank 1: NET-46 0.05, NET-Rand 0.06; rank 2: NET-46 0.04, NET-Rand's 0.05 is NET-46's best (skipped); rank 3:
    # NET-46 0.01 (NET-Rand's 0.02 would be the default's setting)
    assert [c.source for c in found] == ["default", "NET-46 trial 1", "NET-Rand trial 1", "NET-46 trial 0",
                                         "NET-46 trial 3"]
    assert found[0].config == get_task(TASK).ars_for("snn")
    assert [c.config.step_size for c in found[1:]] == [0.05, 0.06, 0.04, 0.01]   # the pruned 0.9 never
    assert len(candidates(plans, TASK, ["NET-46", "NET-Rand"], n_challengers=1)) == 2


@pytest.mark.parametrize(("alive", "means", "expected"), [
    ([0, 1, 2, 3, 4], {0: 1.0, 1: 5.0, 2: 4.0, 3: 3.0, 4: 2.0}, [0, 1, 2, 3]),   # best 3 of 5, and the incumbent
    ([0, 1, 2, 3, 4], {0: 9.0, 1: 5.0, 2: 4.0, 3: 3.0, 4: 2.0}, [0, 1, 2]),
    ([0, 2], {0: 1.0, 2: 4.0}, [0, 2]),                                         # never fewer than two
    ([1, 2, 3], {1: 2.0, 2: 2.0, 3: 1.0}, [1, 2]),                              # ties to the earlier one
])
def test_survivors_by_hand(alive, means, expected):
    assert survivors(alive, means) == expected


def planted(grid, job):
    """Reward planted by the candidate's step size, the row and the seed (what the race should find)."""
    step = dict(grid.ars)["step_size"]
    return 1000 * step + (5.0 if job.architecture == "NET-Rand" else 0.0) + (job.seed - 1100)


calls = []


def planted_runner(job, grid, cache_dir, *, workers=1, progress=False):
    calls.append((job, dict(grid.ars)["step_size"]))
    result = fake_result(job, grid)
    return replace(result, eval_mean=np.full(len(result.eval_steps), planted(grid, job)))


def test_the_race_finds_the_planted_best_keeps_the_incumbent_and_resumes(plans, monkeypatch):
    calls.clear()
    rows, seeds = ["NET-46", "NET-Rand"], (1100, 1101, 1102)
    summary = confirm_family(TASK, rows, plans, seeds=seeds, n_challengers=4, progress=False, runner=planted_runner)
    steps = [c["ars"]["step_size"] for c in summary["candidates"]]
    assert steps == [0.02, 0.05, 0.06, 0.04, 0.01]       # the default's, then the challengers above
    # rung 1: all five; the best 3 by planted mean (0.06, 0.05, 0.04) and the incumbent go on; rung 2: 0.06 and 0.05
    # and the incumbent; rung 3 the same
    assert [c["seeds_raced"] for c in summary["candidates"]] == [3, 3, 3, 2, 1]
    assert len(calls) == 2 * (5 + 4 + 3)
    assert summary["candidates"][summary["winner"]]["ars"]["step_size"] == 0.06
    win = summary["candidates"][2]
    assert win["row_means"] == {"NET-46": pytest.approx(60.0 + 1.0), "NET-Rand": pytest.approx(65.0 + 1.0)}
    vs = summary["versus_default"]   # 1000 x (0.06 - 0.02) on every (row, seed): a constant difference, no test
    assert vs["difference"] == pytest.approx(40.0) and vs["n"] == 6 and vs["p"] is None
    stored = json.loads((plans / "confirm" / TASK / "snn.json").read_text())
    assert stored == json.loads(json.dumps(summary))
    calls.clear()
    again = confirm_family(TASK, rows, plans, seeds=seeds, n_challengers=4, progress=False, runner=planted_runner)
    assert calls == [] and again == summary                    # every run read back from its record
    with pytest.raises(ConstraintError, match=r"holds a race of other seeds \(\[1100, 1101, 1102\] there"):
        confirm_family(TASK, rows, plans, seeds=(1100, 1101, 1103), n_challengers=4, progress=False, runner=planted_runner)
    with pytest.raises(ConstraintError, match=r"other challengers \(4 there, 3 here\)"):
        confirm_family(TASK, rows, plans, seeds=seeds, n_challengers=3, progress=False, runner=planted_runner)
    assert json.loads((plans / "confirm" / TASK / "snn.json").read_text()) == stored and calls == []  # kept as it was
    # the winner adopted as the family's default: the decided race is returned as it is, not raced again
    task = tasks.TASKS[TASK]
    monkeypatch.setitem(tasks.TASKS, TASK, replace(task, ars=ARSConfig(**summary["candidates"][2]["ars"])))
    assert confirm_family(TASK, rows, plans, seeds=seeds, n_challengers=4, progress=False,
                          runner=planted_runner) == summary and calls == []
    (plans / "confirm" / "cache").mkdir()
    (plans / "confirm" / "cache" / "0f206a69fe.json").write_text("{}")   # snn.score's cache beside the summaries
    assert list(read_confirmations(plans)) == [(TASK, "snn")]
    table = confirm_markdown(plans)
    assert "NET-Rand trial 1" in table and "| yes |" in table and "40.00" in table


def planted_only(job, grid, cache_dir, *, workers=1, progress=False):
    """planted_runner without the call log (it runs in worker processes)."""
    result = fake_result(job, grid)
    return replace(result, eval_mean=np.full(len(result.eval_steps), planted(grid, job)))


def test_a_rung_in_parallel_races_as_in_one_process(plans, tmp_path):
    rows = ["NET-46", "NET-Rand"]
    serial = confirm_family(TASK, rows, plans, n_challengers=4, progress=False, runner=planted_only)
    shutil.rmtree(plans / "confirm")
    parallel = confirm_family(TASK, rows, plans, n_challengers=4, jobs=2, progress=False, runner=planted_only)
    assert parallel == serial and serial["candidates"][serial["winner"]]["ars"]["step_size"] == 0.06


def test_paired_interval_against_a_hand_computed_t_interval(plans):
    def noisy(job, grid, cache_dir, *, workers=1, progress=False):
        result = fake_result(job, grid)
        bump = {1100: 3.0, 1101: -1.0, 1102: 4.0}[job.seed] * (dict(grid.ars)["step_size"] == 0.06)
        return replace(result, eval_mean=np.full(len(result.eval_steps), planted(grid, job) + bump))

    summary = confirm_family(TASK, ["NET-46", "NET-Rand"], plans, n_challengers=4, progress=False, runner=noisy)
    d = np.array([40 + b for b in (3.0, -1.0, 4.0)] * 2)
    se = d.std(ddof=1) / np.sqrt(len(d))
    vs = summary["versus_default"]
    assert vs["difference"] == pytest.approx(d.mean())
    assert vs["ci_low"] == pytest.approx(d.mean() - 2.5705818366147395 * se)   # t(0.975, 5)
    assert vs["ci_high"] == pytest.approx(d.mean() + 2.5705818366147395 * se)


def test_refusals(plans):
    rows = ["NET-46", "NET-Rand"]
    for seeds, words in (((1001, 1100), "the plan's tuning seeds"), ((5, 1100), "report seeds"),
                         ((1100, 1100), "distinct seeds")):
        with pytest.raises(ConstraintError, match=words):
            confirm_family(TASK, rows, plans, seeds=seeds, progress=False, runner=planted_runner)
    with pytest.raises(ConstraintError, match="several policy families"):
        confirm_family(TASK, ["NET-46", "MLP-ARS"], plans, progress=False, runner=planted_runner)
    with pytest.raises(ConstraintError, match="not ARS"):
        confirm_family(TASK, ["MLP-PPO"], plans, progress=False, runner=planted_runner)
    with pytest.raises(ConstraintError, match="topokit study tune --tasks MountainCarContinuous-v0 --architectures NET-31"):
        confirm_family(TASK, ["NET-31"], plans, progress=False, runner=planted_runner)


def test_the_race_line_counts_the_jobs_halving_can_run_and_prices_them_at_the_plans_seed_time(plans, monkeypatch):
    for row, trials in (("NET-46", [(600.0, 2), (300.0, 1)]), ("NET-Rand", [(900.0, 3)])):   # 1800 s over 6 seeds
        path = plans / TASK / f"{row}.json"
        data = json.loads(path.read_text())
        data["trials"] = [{"wall_s": wall, "seed_values": dict.fromkeys(map(str, range(n)), 0.0)} for wall, n in trials]
        path.write_text(json.dumps(data))
    rows = ["NET-46", "NET-Rand"]
    head = f"{TASK} snn: 5 candidates x 2 rows, seeds 1100 1101 1102 by halving (5 + 4 + 3 candidates a seed at most): "
    assert race_line(TASK, rows, plans) == head + ("at most 24 jobs, 0 with a record; the other 24 take at most about "
                                                   "2.0 core-hours at the plan's 5 min a seed")
    summary = confirm_family(TASK, rows, plans, n_challengers=4, progress=False, runner=planted_runner)
    assert race_line(TASK, rows, plans).startswith(head + "at most 24 jobs, 24 with a record; the other 0 take")
    task = tasks.TASKS[TASK]
    monkeypatch.setitem(tasks.TASKS, TASK, replace(task, ars=ARSConfig(**summary["candidates"][summary["winner"]]["ars"])))
    assert race_line(TASK, rows, plans) == f"{TASK} snn: decided, the default is its winner (NET-Rand trial 1)"


def kind_planted(job, grid, cache_dir, *, workers=1, progress=False):
    """0.05 suits the brain rows only (100 there, 0 on NET-Rand), 0.06 every row (65 on brain rows, 60 on
    NET-Rand), every other setting 10; plus the seed, the same for all."""
    step, brain = dict(grid.ars)["step_size"], job.architecture != "NET-Rand"
    value = {0.05: 100.0 if brain else 0.0, 0.06: 65.0 if brain else 60.0}.get(step, 10.0)
    result = fake_result(job, grid)
    return replace(result, eval_mean=np.full(len(result.eval_steps), value + (job.seed - 1100)))


def test_weighting_by_kind_picks_what_suits_both_kinds_and_by_row_what_suits_the_majority(plans):
    _plan(plans, "NET-31", [("COMPLETE", 95.0, 0.05), ("COMPLETE", 5.0, 0.07), ("COMPLETE", 4.0, 0.08),
                            ("COMPLETE", 3.0, 0.09)])
    rows = ["NET-31", "NET-46", "NET-Rand"]     # two brain rows, one random
    assert "(weighted by kind)" in race_line(TASK, rows, plans)
    assert "(weighted by kind)" not in race_line(TASK, rows, plans, weighting="rows")
    by_row = confirm_family(TASK, rows, plans, weighting="rows", progress=False, runner=kind_planted)
    by_kind = confirm_family(TASK, rows, plans, progress=False, runner=kind_planted)   # the default: kinds
    win = {s["weighting"]: s["candidates"][s["winner"]] for s in (by_row, by_kind)}
    # by row: 0.05 scores (100 + 100 + 0) / 3 = 66.7 > 0.06's (65 + 65 + 60) / 3 = 63.3 (plus the mean seed offset 1)
    assert win["rows"]["ars"]["step_size"] == 0.05 and win["rows"]["score"] == pytest.approx(100 * 2 / 3 + 1)
    # by kind: 0.05 scores (100 + 0) / 2 = 50 < 0.06's (65 + 60) / 2 = 62.5
    assert win["kinds"]["ars"]["step_size"] == 0.06 and win["kinds"]["score"] == pytest.approx(62.5 + 1)
    assert win["kinds"]["mean"] == pytest.approx(190 / 3 + 1)      # the plain mean is kept beside the score
    assert (plans / "confirm" / TASK / "snn.json").exists() and (plans / "confirm" / TASK / "snn-kinds.json").exists()
    assert sorted(read_confirmations(plans)) == [(TASK, "snn"), (TASK, "snn-kinds")]
    table = confirm_markdown(plans)
    assert "| kinds |" in table and "| rows |" in table
    # every candidate reached the last seed but the two planted at 10 everywhere (0.07 and 0.04, dropped after
    # seed 1): the finalists are 0.02, 0.05, 0.06; the brain rows' own pick is 0.05 (100), NET-Rand's 0.06 (60)
    assert [c["ars"]["step_size"] for c in by_kind["candidates"]] == [0.02, 0.05, 0.06, 0.07, 0.04]
    assert [c["seeds_raced"] for c in by_kind["candidates"]] == [3, 3, 3, 1, 1]
    assert row_picks(by_kind) == {"NET-31": 1, "NET-46": 1, "NET-Rand": 2}
    assert "| NET-31, NET-46 |" in table and "| NET-Rand |" in table        # the picked_by column
    # brain_minus_random: 0.05 gives the brain rows 100 and NET-Rand 0, 0.06 65 and 60 (the seed offsets cancel)
    assert "| 100.000 |" in table and "| 5.000 |" in table
    with pytest.raises(UnknownNameError, match="weighting"):
        confirm_family(TASK, rows, plans, weighting="seeds", progress=False, runner=kind_planted)


@pytest.mark.parametrize("rows", [["NET-46"], ["NET-46", "NET-Rand"]])
def test_kinds_of_as_many_rows_race_by_row_whatever_the_weighting(plans, rows):
    by_kind = confirm_family(TASK, rows, plans, progress=False, runner=planted_only)
    assert by_kind["weighting"] == "rows" and (plans / "confirm" / TASK / "snn.json").exists()
    assert [c["score"] for c in by_kind["candidates"]] == [c["mean"] for c in by_kind["candidates"]]


def _summary(rows, candidates, winner=0, seeds=(1100, 1101, 1102), weighting="kinds"):
    """A race summary by hand: ``candidates`` is a list of (step_size, seeds_raced, {row: mean})."""
    return {"task": TASK, "family": "snn", "rows": rows, "seeds": list(seeds), "n_challengers": len(candidates) - 1,
            "weighting": weighting, "winner": winner,
            "versus_default": {"difference": 0.0, "ci_low": None, "ci_high": None, "p": None, "n": 0},
            "candidates": [{"source": f"c{i}", "ars": _ars(step), "seeds_raced": raced, "row_means": means,
                            "mean": 0.0, "score": 0.0} for i, (step, raced, means) in enumerate(candidates)]}


def test_a_rows_pick_is_its_best_finalist_ties_to_the_earlier_one():
    rows = ["NET-46", "NET-Rand"]
    summary = _summary(rows, [(0.02, 3, {"NET-46": 50.0, "NET-Rand": 40.0}),
                              (0.05, 1, {"NET-46": 99.0, "NET-Rand": 99.0}),    # best on both, but out after seed 1
                              (0.06, 3, {"NET-46": 60.0, "NET-Rand": 40.0}),    # NET-Rand: ties with the incumbent
                              (0.04, 2, {"NET-46": 70.0, "NET-Rand": 80.0})])   # out after seed 2
    assert row_picks(summary) == {"NET-46": 2, "NET-Rand": 0}
    assert row_picks({**summary, "seeds": [1100, 1101]}) == {"NET-46": 3, "NET-Rand": 3}   # a two-seed race


def test_race_picks_come_from_the_race_that_decided_the_default(plans, monkeypatch):
    rows = ["NET-31", "NET-46", "NET-Rand"]
    folder = plans / "confirm" / TASK
    folder.mkdir(parents=True)
    picks = {"NET-31": 50.0, "NET-46": 10.0, "NET-Rand": 10.0}
    kinds = _summary(rows, [(0.02, 3, {"NET-31": 40.0, "NET-46": 40.0, "NET-Rand": 40.0}),
                            (0.05, 3, picks), (0.06, 3, {"NET-31": 10.0, "NET-46": 10.0, "NET-Rand": 60.0})])
    by_row = _summary(rows, [(0.02, 3, {"NET-31": 40.0, "NET-46": 40.0, "NET-Rand": 40.0}),
                             (0.07, 3, {"NET-31": 90.0, "NET-46": 90.0, "NET-Rand": 90.0})], weighting="rows")
    (folder / "snn.json").write_text(json.dumps(by_row))
    (folder / "snn-kinds.json").write_text(json.dumps(kinds))
    # both races kept the default (0.02, the fixture's): the race by kind decides, each row its own finalist
    assert race_picks(plans) == {(TASK, "NET-31"): _ars(0.05), (TASK, "NET-46"): _ars(0.02),
                                 (TASK, "NET-Rand"): _ars(0.06)}
    (folder / "snn-kinds.json").unlink()
    assert race_picks(plans) == {(TASK, row): _ars(0.07) for row in rows}
    # a default changed since the race (its winner is no longer the default): no picks from it
    task = tasks.TASKS[TASK]
    monkeypatch.setitem(tasks.TASKS, TASK, replace(task, ars=ARSConfig(4, 2, 0.03, 0.3)))
    assert race_picks(plans) == {}
