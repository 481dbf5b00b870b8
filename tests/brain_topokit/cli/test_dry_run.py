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
    out.mkdir()
    assert main([*argv, "--out", str(out), "--dry-run", "--quiet"]) == 0
    assert capsys.readouterr().out.startswith(line)
    assert list(out.iterdir()) == []
