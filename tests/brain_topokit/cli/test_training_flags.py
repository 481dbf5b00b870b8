"""The ARS flags shared by ``score``, ``search``, ``structure`` and ``study``: a bad value is refused
before any job starts, in the flag's own words, exit 2 with one line (``--directions 0`` once failed
inside every job with ZeroDivisionError and the study recorded each job as failed; ``--step-size nan``
trained and reported 0.00)."""

import json

import pytest

from brain_topokit.cli.main import main

BAD_ARS = [(["--directions", "0"], "--directions must be 1 or more"),
           (["--top-directions", "0"], "--top-directions must be 1 or more"),
           (["--directions", "2", "--top-directions", "3"], "--top-directions (3) must be at most --directions (2)"),
           (["--step-size", "nan"], "--step-size must be a finite number > 0"),
           (["--step-size", "-0.1"], "--step-size must be a finite number > 0"),
           (["--noise", "inf"], "--noise must be a finite number > 0")]


def _one_line_error(capsys, argv, expected):
    assert main(argv) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and err[0].startswith(f"topokit {argv[0]}: error: ") and expected in err[0], err


@pytest.mark.parametrize("flags, expected", BAD_ARS, ids=[" ".join(f) for f, _ in BAD_ARS])
def test_score_refuses_a_bad_ars_flag_before_training(flags, expected, capsys, tmp_path):
    _one_line_error(capsys, ["score", "linear", "--task", "MountainCarContinuous-v0", "--steps", "1000",
                             "--cache", str(tmp_path / "cache"), *flags], expected)
    assert not list((tmp_path / "cache").glob("*.json"))


@pytest.mark.parametrize("flags, expected", BAD_ARS, ids=[" ".join(f) for f, _ in BAD_ARS])
def test_study_refuses_a_bad_ars_flag_instead_of_failing_every_job(flags, expected, capsys, tmp_path):
    _one_line_error(capsys, ["study", "paper", "--seeds", "1", "--steps", "1000", "--tasks", "MountainCarContinuous",
                             "--architectures", "MLP-ARS", "--out", str(tmp_path / "study"), *flags], expected)
    assert not (tmp_path / "study" / "jobs").exists()


@pytest.mark.parametrize("argv, expected", [
    (["study", "paper", "--select-top", "-1"], "--select-top must be 0 or more, got -1"),
    (["study", "paper", "--seeds", "0"], "--seeds must be 1 or more"),
    (["study", "paper", "--max-episode-steps", "0"], "--max-episode-steps must be 1 or more"),
    (["structure", "--select-top", "-1"], "--select-top must be 1 or more, got -1"),
    (["pipeline", "--score-steps", "-1"], "--score-steps must be 0 or more, got -1"),
    (["pipeline", "--score-task", "Hopper-v9"], "unknown task"),
], ids=["study select-top -1", "study seeds 0", "study max-episode-steps 0", "structure select-top -1",
        "pipeline score-steps -1", "pipeline unknown score task"])
def test_counts_and_names_are_refused_before_any_stage_runs(argv, expected, capsys, tmp_path):
    """``--select-top -1`` was used as a Python slice (every candidate but one), ``--score-steps -1``
    behaved like 0, an unknown ``--score-task`` was found only after the link-community stage."""
    _one_line_error(capsys, [*argv, "--out", str(tmp_path / "out")], expected)
    assert not any((tmp_path / "out").glob("*")) if (tmp_path / "out").exists() else True


@pytest.mark.parametrize("argv, expected", [
    (["score", "net46", "--motor-population", "0"], "--motor-population must be 1 or more, got 0"),
    (["score", "mlp", "--motor-population", "4"], "the baseline 'mlp' has no motor regions"),
    (["train", "net46", "--motor-population", "-3"], "--motor-population must be 1 or more, got -3")])
def test_motor_population_flag_is_checked_before_training(argv, expected, capsys, tmp_path):
    _one_line_error(capsys, [*argv, "--task", "MountainCarContinuous-v0", "--steps", "1000",
                             *(["--cache", str(tmp_path / "c")] if argv[0] == "score" else ["--out", str(tmp_path / "o")])],
                    expected)
    assert not (tmp_path / "o" / "policy.npz").exists()


def test_tuned_by_race_and_reuse_need_their_folders(capsys, tmp_path):
    """``--tuned-by`` alone, a folder whose races decided no default (here none ran), or a ``--reuse`` folder
    that is no study's, is refused before the study folder is made."""
    base = ["study", "paper", "--seeds", "1", "--tasks", "MountainCarContinuous", "--architectures", "NET-46",
            "--out", str(tmp_path / "study")]
    _one_line_error(capsys, [*base, "--tuned-by", "race"], "give --tuned DIR as well")
    (tmp_path / "plan").mkdir()
    _one_line_error(capsys, [*base, "--tuned", str(tmp_path / "plan"), "--tuned-by", "race"],
                    "no race there decided a default")
    _one_line_error(capsys, [*base, "--reuse", str(tmp_path / "plan")], f"--reuse {tmp_path / 'plan'}: no study folder")
    for plan in ("plan", "plan2"):     # two folders that both finished NET-46's MountainCar plan
        (tmp_path / plan / "MountainCarContinuous-v0").mkdir(parents=True, exist_ok=True)
        (tmp_path / plan / "MountainCarContinuous-v0" / "NET-46.json").write_text(json.dumps(
            {"plan": {"n_trials": 1}, "n_finished": 1, "best": {"ars": {"step_size": 0.01}}}))
    _one_line_error(capsys, [*base, "--tuned", str(tmp_path / "plan"), str(tmp_path / "plan2")],
                    "give NET-46 on MountainCarContinuous-v0 more than once")
    assert not (tmp_path / "study").exists()
