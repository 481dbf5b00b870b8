"""``topokit tune``: a tiny study that resumes from its SQLite file, and bad input in one line."""

from __future__ import annotations

import json

from brain_topokit.cli.main import main

TINY = ["--task", "MountainCarContinuous-v0", "--steps", "4000", "--quiet"]


def test_tune_runs_and_resumes(tmp_path, capsys):
    db = tmp_path / "tune.db"
    assert main(["tune", "linear", "--trials", "2", "--storage", str(db), *TINY]) == 0
    first = json.loads(capsys.readouterr().out)
    assert first["trials"] == 2 and set(first["best_params"]) <= {"step_size", "noise", "n_directions", "top_fraction"}
    assert main(["tune", "linear", "--trials", "3", "--storage", f"sqlite:///{db}", *TINY]) == 0  # optuna's URL form
    assert json.loads(capsys.readouterr().out)["trials"] == 3  # two from the file, one new


def test_bad_input_is_one_line(tmp_path, capsys):
    not_a_db = tmp_path / "notes.txt"
    not_a_db.write_text("my notes")
    space = tmp_path / "space.json"
    space.write_text(json.dumps({"stepsize": [0.01, 0.1]}))
    for argv, match in ((["tune", "linear", "--storage", str(not_a_db), *TINY], "notes.txt"),
                        (["tune", "linear", "--storage", str(tmp_path / "a.db"), "--space", str(space), *TINY],
                         "stepsize"),
                        (["tune", "linear", "--trials", "0", "--storage", str(tmp_path / "b.db"), *TINY], "--trials")):
        assert main(argv) == 2
        err = capsys.readouterr().err.strip()
        assert len(err.splitlines()) == 1 and "Traceback" not in err and match in err, err
    assert not_a_db.read_text() == "my notes"


def test_ppo_space_names_sb3_options(tmp_path, capsys):
    import pytest

    pytest.importorskip("stable_baselines3")
    space = tmp_path / "space.json"
    space.write_text(json.dumps({"step_size": [0.01, 0.1]}))  # an ARS parameter: PPO has none
    assert main(["tune", "ppo", "--storage", str(tmp_path / "p.db"), "--space", str(space), *TINY]) == 2
    err = capsys.readouterr().err.strip()
    assert len(err.splitlines()) == 1 and "'step_size'" in err and "n_steps" in err, err


def test_study_tune_bad_input_is_one_line(tmp_path, capsys):
    base = ["study", "tune", "--out", str(tmp_path / "t"), "--quiet"]
    for argv, match in (([*base, "--tasks", "CartPole", "--trials", "1"], "CartPole"),
                        ([*base, "--tasks", "MountainCarContinuous", "--trials", "0"], "--trials"),
                        ([*base, "--tasks", "MountainCarContinuous", "--seeds", "-1"], "--seeds"),
                        ([*base, "--tasks", "MountainCarContinuous", "--architectures", "NET-47"], "NET-47"),
                        ([*base, "--tasks", "MountainCarContinuous", "--directions", "0", "4"], "--directions"),
                        ([*base, "--tasks", "MountainCarContinuous", "--directions", "4", "4"], "--directions"),
                        ([*base, "--tasks", "MountainCarContinuous", "--noise", "0.3", "0.1"], "--noise")):
        assert main(argv) == 2
        err = capsys.readouterr().err.strip()
        assert len(err.splitlines()) == 1 and "Traceback" not in err and match in err, err
    assert not (tmp_path / "t" / "MountainCarContinuous-v0.db").exists()   # refused before any work


def test_study_confirm_bad_input_is_one_line(tmp_path, capsys):
    plan = tmp_path / "plan"
    (plan / "MountainCarContinuous-v0").mkdir(parents=True)
    (plan / "MountainCarContinuous-v0" / "NET-46.json").write_text(json.dumps(
        {"plan": {"n_trials": 16, "steps": 300000, "seeds": [1000, 1001, 1002], "eval_episodes": 5}, "n_finished": 3}))
    base = ["study", "confirm", "--tasks", "MountainCarContinuous", "--out", str(plan), "--quiet"]
    for argv, match in (([*base, "--architectures", "NET-46", "--seeds", "5"], "--seeds must be 1000"),
                        ([*base, "--architectures", "NET-46", "--seeds", "1002", "1100"], "--seeds 1002 1100 share"),
                        ([*base, "--architectures", "NET-46", "--seeds", "1100", "1100"], "repeats"),
                        ([*base, "--architectures", "MLP-PPO"], "not ARS"),
                        ([*base, "--architectures", "NET-46", "--challengers", "0"], "--challengers"),
                        ([*base, "--architectures", "NET-46"], "3 finished trials"),
                        (["study", "confirm", "--tasks", "HalfCheetah", "--architectures", "NET-46", "--out",
                          str(tmp_path / "none")], "no such folder")):
        assert main(argv) == 2
        err = capsys.readouterr().err.strip()
        assert len(err.splitlines()) == 1 and "Traceback" not in err and match in err, err
    assert not (plan / "confirm").exists()   # refused before any work


def test_study_tune_says_where_a_row_stands_and_prices_the_rest(tmp_path, capsys):
    argv = ["study", "tune", "--tasks", "MountainCarContinuous", "--architectures", "MLP-ARS", "--steps", "4000",
            "--seeds", "1000", "--out", str(tmp_path), "--quiet"]
    assert main([*argv, "--trials", "1"]) == 0
    assert capsys.readouterr().out.splitlines()[0] == "MountainCarContinuous-v0 MLP-ARS: 0 of 1 trials finished"
    assert main([*argv, "--trials", "3"]) == 0
    first = capsys.readouterr().out.splitlines()[0]
    wall = json.loads((tmp_path / "MountainCarContinuous-v0" / "MLP-ARS.json").read_text())["trials"][0]["wall_s"]
    assert first.startswith("MountainCarContinuous-v0 MLP-ARS: 1 of 3 trials finished; the other 2 (any running in "
                            f"another process among them) take about {2 * wall / 3600:.1f} core-hours")
