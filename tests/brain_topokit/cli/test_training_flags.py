"""The ARS flags shared by ``score``, ``search``, ``structure`` and ``study``: a bad value is refused
before any job starts, in the flag's own words, exit 2 with one line (``--directions 0`` once failed
inside every job with ZeroDivisionError and the study recorded each job as failed; ``--step-size nan``
trained and reported 0.00)."""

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
