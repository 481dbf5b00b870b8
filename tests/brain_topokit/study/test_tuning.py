"""brain_topokit.study.tuning: one protocol for every row (same space and enqueued points per optimiser
family, the zoo's entry inside the PPO space), records after every trial, no silent mixing on resume."""

import json

import pytest

pytest.importorskip("optuna")

from topokit.errors import ConstraintError

from brain_topokit.study.grid import PAPER_ARCHITECTURES, rule
from brain_topokit.study.tuning import TuningPlan, enqueued, search_space, tune_row
from snn.tasks import get_task
from snn.tuning import _distribution

TASKS = ("MountainCarContinuous-v0", "HalfCheetah-v4", "Humanoid-v4", "HumanoidStandup-v4")
ARS_ROWS = [a for a in PAPER_ARCHITECTURES if rule(a) == "ARS"]
PPO_ROWS = [a for a in PAPER_ARCHITECTURES if rule(a) != "ARS"]


@pytest.mark.parametrize("task", TASKS)
def test_every_row_of_a_family_gets_the_same_space_and_first_points(task):
    for rows in (ARS_ROWS, PPO_ROWS):
        assert len({repr(search_space(task, a)) for a in rows}) == 1
    assert len({repr(enqueued(task, a)) for a in ARS_ROWS}) == 1
    points = enqueued(task, "NET-46")
    space = search_space(task, "NET-46")
    # every ARS family's current default inside the default plan's space is tried first, by every ARS row
    for family in ("snn", "mlp", "lstm", "linear"):
        a = get_task(task).ars_for(family)
        inside = a.n_directions in space["n_directions"] and space["noise"][0] <= a.noise <= space["noise"][1] \
            and space["step_size"][0] <= a.step_size <= space["step_size"][1]
        point = {"step_size": a.step_size, "noise": a.noise, "n_directions": a.n_directions,
                 "top_fraction": a.top_directions / a.n_directions}
        assert (point in points) == inside, (task, family, point)


@pytest.mark.parametrize("task", TASKS)
@pytest.mark.parametrize("row", ["NET-46", *PPO_ROWS])
def test_enqueued_points_lie_in_the_space(task, row):
    pytest.importorskip("stable_baselines3")
    space = search_space(task, row)
    for point in enqueued(task, row):
        for name, value in point.items():
            dist = _distribution(name, space[name])
            assert dist._contains(dist.to_internal_repr(value)), (name, value, space[name])


def test_a_plan_with_more_directions_and_another_noise_range():
    task = "MountainCarContinuous-v0"
    wide = TuningPlan(directions=(2, 4, 8, 16), noise=(0.01, 1.0))
    space = search_space(task, "NET-46", wide)
    assert space["n_directions"] == [2, 4, 8, 16] and space["noise"] == (0.01, 1.0, "log")
    assert search_space(task, "NET-46") == {**space, "n_directions": [2, 4], "noise": (0.05, 1.0, "log")}
    default, more = enqueued(task, "NET-46"), enqueued(task, "NET-46", wide)
    assert all(p in more for p in default)
    assert all(p["n_directions"] in (8, 16) for p in more if p not in default)   # only the wider N adds points
    # a default outside a plan's space is not enqueued (optuna would refuse it): MLP-ARS's nu 0.0508, LSTM's 0.132
    narrow = enqueued(task, "NET-46", TuningPlan(noise=(0.2, 1.0)))
    assert [p["noise"] for p in narrow] == [0.3]


@pytest.mark.parametrize("kw, match", [({"directions": ()}, "directions"), ({"directions": (4, 4)}, "directions"),
                                       ({"directions": (0, 4)}, "directions"), ({"directions": (2.5,)}, "directions"),
                                       ({"noise": (0.3, 0.1)}, "noise"), ({"noise": (0.0, 0.1)}, "noise"),
                                       ({"noise": (0.1,)}, "noise")])
def test_a_bad_plan_space_is_refused_before_any_work(tmp_path, kw, match):
    with pytest.raises(ConstraintError, match=match):
        tune_row("MountainCarContinuous-v0", "NET-46", tmp_path, n_trials=1, steps=8000, progress=False, **kw)
    assert not (tmp_path / "MountainCarContinuous-v0.db").exists()


def test_zoo_entry_of_mountaincar_is_enqueued_for_ppo():
    pytest.importorskip("stable_baselines3")
    (point,) = enqueued("MountainCarContinuous-v0", "MLP-PPO")
    # rl-baselines3-zoo hyperparams/ppo.yml, MountainCarContinuous-v0
    assert point["n_steps"] == 8 and point["gamma"] == 0.9999 and point["learning_rate"] == pytest.approx(7.77e-05)


def test_tune_row_records_every_trial_and_refuses_another_plan(tmp_path):
    kw = dict(n_trials=2, steps=8000, seeds=(1000, 1001), progress=False)
    study = tune_row("MountainCarContinuous-v0", "MLP-ARS", tmp_path, **kw)
    summary = json.loads((tmp_path / "MountainCarContinuous-v0" / "MLP-ARS.json").read_text())
    assert (tmp_path / "MountainCarContinuous-v0.db").stat().st_size > 0
    finished = [t for t in study.trials if t.state.name in ("COMPLETE", "PRUNED")]   # enqueued points may wait
    assert summary["n_finished"] == 2 == len(finished) and summary["plan"]["seeds"] == [1000, 1001]
    first = summary["trials"][0]
    assert first["params"] == enqueued("MountainCarContinuous-v0", "MLP-ARS")[0]   # the shared first point
    assert first["state"] == "COMPLETE" and first["value"] == pytest.approx(sum(first["seed_values"].values()) / 2)
    assert summary["seeds_run"] == sum(len(t["seed_values"]) for t in summary["trials"])
    from brain_topokit.study.tuning import fairness_markdown

    text = fairness_markdown(tmp_path)
    assert "| MountainCarContinuous-v0 | MLP-ARS | ARS | 2 | 2 |" in text
    others = ", ".join(a for a in PAPER_ARCHITECTURES if a != "MLP-ARS")
    assert f"has not started (they train their family defaults, see Settings per row): MountainCarContinuous-v0: {others}." in text
    with pytest.raises(ConstraintError, match=r"seeds: stored \[1000, 1001\], given \[1000, 1001, 1002\]"):
        tune_row("MountainCarContinuous-v0", "MLP-ARS", tmp_path, **{**kw, "seeds": (1000, 1001, 1002)})


def test_only_rows_whose_tuning_is_complete_give_a_setting(tmp_path):
    from brain_topokit.study.tuning import tuned_settings

    ars = {"n_directions": 2, "top_directions": 2, "step_size": 0.01, "noise": 0.1, "reward_shift": 0.0}
    folder = tmp_path / "MountainCarContinuous-v0"
    folder.mkdir()
    for row, finished, best in (("NET-46", 16, {"ars": ars, "value": 95.0}), ("NET-Rand", 9, {"ars": ars, "value": 90.0}),
                                ("MLP-PPO", 16, {"options": {"n_steps": 8}, "value": 80.0}), ("MLP-ARS", 16, None)):
        (folder / f"{row}.json").write_text(json.dumps({"plan": {"n_trials": 16}, "n_finished": finished, "best": best}))
    assert tuned_settings(tmp_path) == {("MountainCarContinuous-v0", "NET-46"): ars}


def test_trials_beyond_the_plan_take_no_part_in_the_summary(tmp_path):
    import optuna

    from brain_topokit.study.tuning import TuningPlan, write_summary

    study = optuna.create_study(direction="maximize")
    dist = {"noise": optuna.distributions.FloatDistribution(0.01, 0.3)}
    for value in (1.0, 3.0, 2.0, 9.0, 0.5):   # trials 3 and 4 come from a second process, beyond 3 trials
        study.add_trial(optuna.trial.create_trial(params={"noise": 0.1}, distributions=dist, value=value))
    write_summary(tmp_path / "row.json", study, TuningPlan(n_trials=3, steps=1000, seeds=(1000,)), "T", "NET-46")
    summary = json.loads((tmp_path / "row.json").read_text())
    assert summary["n_finished"] == 3 and [t["number"] for t in summary["trials"]] == [0, 1, 2]
    assert summary["best"]["trial"] == 1 and summary["beyond_plan"] == [3, 4]
    from brain_topokit.study.tuning import fairness_markdown

    (tmp_path / "T").mkdir()
    (tmp_path / "row.json").rename(tmp_path / "T" / "NET-46.json")
    text = fairness_markdown(tmp_path)
    assert "| T | NET-46 | ARS | 3 | 3 | 1 |" in text and "T NET-46: trials 3, 4." in text  # 3 trials of one setting


def test_a_retried_trial_is_counted_once_and_names_the_trial_it_retries(tmp_path):
    import optuna

    from brain_topokit.study.tuning import TuningPlan, write_summary

    study = optuna.create_study(direction="maximize")
    dist = {"noise": optuna.distributions.FloatDistribution(0.01, 0.3)}
    study.add_trial(optuna.trial.create_trial(params={"noise": 0.1}, distributions=dist, value=1.0,
                                              state=optuna.trial.TrialState.PRUNED, user_attrs={"seed1000": 1.0}))
    study.add_trial(optuna.trial.create_trial(params={"noise": 0.2}, distributions=dist, state=optuna.trial.TrialState.FAIL,
                                              user_attrs={"seed1000": 4.0, "interrupted": True}))
    study.add_trial(optuna.trial.create_trial(params={"noise": 0.2}, distributions=dist, value=5.0,
                                              user_attrs={"seed1000": 4.0, "seed1001": 6.0},
                                              system_attrs={"retry_history": [1]}))
    write_summary(tmp_path / "row.json", study, TuningPlan(n_trials=2, steps=1000, seeds=(1000, 1001)), "T", "NET-46")
    summary = json.loads((tmp_path / "row.json").read_text())
    assert summary["n_finished"] == 2 and summary["seeds_run"] == 3 and summary["best"]["trial"] == 2
    assert [(t["number"], t.get("retry_of")) for t in summary["trials"]] == [(0, None), (2, [1])]


def test_a_trial_is_priced_at_its_rows_median_else_its_tasks(tmp_path):
    from brain_topokit.study.tuning import read_summaries, trial_seconds

    for row, walls in (("NET-46", [60.0, 600.0, 120.0]), ("NET-Rand", [30.0, None])):
        (tmp_path / "T").mkdir(exist_ok=True)
        (tmp_path / "T" / f"{row}.json").write_text(json.dumps({"trials": [{"wall_s": w} for w in walls]}))
    summaries = read_summaries(tmp_path)
    assert trial_seconds(summaries, "T", "NET-46") == (120.0, "NET-46's")
    assert trial_seconds(summaries, "T", "NET-Rand") == (30.0, "NET-Rand's")
    assert trial_seconds(summaries, "T", "NET-49") == (90.0, "T's rows'")   # median of 60, 600, 120, 30
    assert trial_seconds(summaries, "U", "NET-46") is None


def test_tune_row_refuses_to_shrink_a_rows_plan(tmp_path):
    from topokit.errors import ConstraintError

    from brain_topokit.study.tuning import tune_row

    (tmp_path / "MountainCarContinuous-v0").mkdir()
    (tmp_path / "MountainCarContinuous-v0" / "NET-46.json").write_text(json.dumps({"plan": {"n_trials": 16},
                                                                                   "n_finished": 9}))
    with pytest.raises(ConstraintError, match=r"its plan has 16 trials \(9 finished\); a plan of 8 would judge"):
        tune_row("MountainCarContinuous-v0", "NET-46", tmp_path, n_trials=8, steps=4000, progress=False)
    assert not (tmp_path / "MountainCarContinuous-v0.db").exists()
