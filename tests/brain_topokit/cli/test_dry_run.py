"""`--dry-run` of the long commands: one line of what is done and what the rest costs; nothing trained or written."""

from __future__ import annotations

import pytest

from brain_topokit.cli.main import main

TINY = ["--seeds", "2", "--steps", "400", "--eval-every", "200", "--eval-episodes", "1"]


@pytest.mark.parametrize("argv, line", [
    (["study", "paper", "--tasks", "MountainCarContinuous", "--architectures", "NET-46", "MLP-ARS", *TINY],
     "4 jobs, 0 with a current record in --out; 4 in cells with no record in --out (not estimated)"),
    (["variance", "--tasks", "MountainCarContinuous-v0", "--brain", "net46", *TINY],
     "3 topologies x 1 tasks x 2 seeds = 6 jobs, 0 with a current record in --out; the other 6 take about"),
])
def test_a_dry_run_says_what_is_left_and_writes_nothing(tmp_path, capsys, argv, line):
    out = tmp_path / "out"
    assert main([*argv, "--out", str(out), "--dry-run", "--quiet"]) == 0
    assert capsys.readouterr().out.startswith(line)
    assert list(tmp_path.iterdir()) == []   # not even --out


def test_a_dry_run_of_a_tuning_plan_says_where_each_row_stands(tmp_path, capsys):
    argv = ["study", "tune", "--tasks", "MountainCarContinuous", "--architectures", "MLP-ARS", "--steps", "4000",
            "--seeds", "1000", "--out", str(tmp_path / "plan"), "--quiet"]
    assert main([*argv, "--trials", "2", "--dry-run"]) == 0
    assert capsys.readouterr().out == "MountainCarContinuous-v0 MLP-ARS: 0 of 2 trials finished\n"
    assert not (tmp_path / "plan").exists()
    assert main([*argv, "--trials", "1"]) == 0
    capsys.readouterr()
    assert main([*argv, "--trials", "3", "--dry-run"]) == 0
    assert capsys.readouterr().out.startswith("MountainCarContinuous-v0 MLP-ARS: 1 of 3 trials finished; the other 2 ")
    assert main([*argv, "--trials", "0", "--dry-run"]) == 2   # bad input is refused before the dry run too


def test_a_plan_of_fewer_trials_than_a_rows_stored_one_is_refused_before_any_row_trains(tmp_path, capsys):
    argv = ["study", "tune", "--tasks", "MountainCarContinuous", "--steps", "4000", "--seeds", "1000",
            "--out", str(tmp_path), "--quiet"]
    assert main([*argv, "--architectures", "MLP-ARS", "--trials", "2"]) == 0
    summary = (tmp_path / "MountainCarContinuous-v0" / "MLP-ARS.json").read_text()
    capsys.readouterr()
    assert main([*argv, "--architectures", "LSTM-ARS", "MLP-ARS", "--trials", "1"]) == 2
    err = capsys.readouterr().err.strip()
    assert err == ("topokit study: error: MountainCarContinuous-v0 MLP-ARS: its plan has 2 trials (2 finished); a plan "
                   "of 1 would judge it on its first 1 only: give n_trials (--trials) >= 2, or another folder (--out)")
    assert not (tmp_path / "MountainCarContinuous-v0" / "LSTM-ARS.json").exists()    # no row trained
    assert (tmp_path / "MountainCarContinuous-v0" / "MLP-ARS.json").read_text() == summary


def test_a_dry_run_of_a_race_refuses_an_unfinished_plan_in_one_line(tmp_path, capsys):
    (tmp_path / "plan").mkdir()
    assert main(["study", "confirm", "--tasks", "MountainCarContinuous", "--architectures", "MLP-ARS",
                 "--out", str(tmp_path / "plan"), "--dry-run"]) == 2
    err = capsys.readouterr().err.strip()
    assert len(err.splitlines()) == 1 and "has 0 finished trials" in err and "topokit study tune" in err
    assert list((tmp_path / "plan").iterdir()) == []
