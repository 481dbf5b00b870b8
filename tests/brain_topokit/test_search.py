"""``topokit search``: the output contract on a tiny race, and the bad inputs (exit 2, one line)."""

from __future__ import annotations

import json

import pandas as pd
import pytest

from brain_topokit.cli.main import main
from tests.support.graphs import SIX_LAYERS, two_path_layered

TINY = ["--task", "MountainCarContinuous-v0", "--steps", "2000", "--eval-every", "2000", "--eval-episodes", "1",
        "--directions", "2", "--top-directions", "1", "--quiet"]


def small(tmp_path, name="small", layers=SIX_LAYERS):
    return str(two_path_layered(name, layers=layers).save(tmp_path / f"{name}.json"))


def test_output_contract(tmp_path, capsys):
    out = tmp_path / "out"
    assert main(["search", small(tmp_path), "linear", "--nulls", "1", "--budget", "24000", "--min-seeds", "2",
                 "--out", str(out), *TINY]) == 0
    ranking = pd.read_csv(out / "ranking.csv")
    assert list(ranking.columns) == ["candidate", "rank", "n_seeds", "env_steps", "final_mean", "ci_low", "ci_high",
                                     "eliminated_round"]
    assert set(ranking.candidate) == {"small", "small null0", "linear"} and ranking["rank"].tolist() == [1, 2, 3]
    assert (ranking.env_steps == ranking.n_seeds * 2000).all() and ranking.env_steps.sum() <= 24000
    decision = json.loads((out / "decision.json").read_text())
    assert set(decision) >= {"winner", "separated", "confidence", "test", "env_steps_total"}
    assert decision["winner"] == ranking.candidate[0] and decision["env_steps_total"] == ranking.env_steps.sum()
    curves = pd.read_csv(out / "curves.csv")
    assert set(curves.candidate) == set(ranking.candidate)
    assert (out / "race.png").read_bytes()[:4] == b"\x89PNG" and "race.png" in (out / "report.md").read_text()
    assert "winner" in capsys.readouterr().out


def one_line_error(capsys, argv, match):
    assert main(argv) == 2
    err = capsys.readouterr().err.strip()
    assert len(err.splitlines()) == 1 and "Traceback" not in err and match in err, err


def test_bad_input(tmp_path, capsys, monkeypatch):
    good = small(tmp_path)
    out = ["--out", str(tmp_path / "o")]
    one_line_error(capsys, ["search", good, good, "--budget", "100000", *out, *TINY], "two candidates are named 'small'")
    one_line_error(capsys, ["search", good, "--budget", "100000", *out, *TINY], "at least two candidates, got 1")
    headless = small(tmp_path, "headless", ("hidden", "hidden", "hidden", "hidden", "motor", "motor"))
    one_line_error(capsys, ["search", good, headless, "--budget", "100000", *out, *TINY],
                   "candidate 'headless' has no input node")
    one_line_error(capsys, ["search", good, "linear", "--budget", "1000", *out, *TINY], "smaller than one round")
    one_line_error(capsys, ["search", good, "linear", "--budget", "100000", "--confidence", "1.5", *out, *TINY],
                   "--confidence must be a number > 0 and < 1, got 1.5")
    one_line_error(capsys, ["search", good, "linear", "--budget", "100000", "--out", good, *TINY], "is a file; give a folder")
    one_line_error(capsys, ["search", str(tmp_path / "nope.json"), "linear", "--budget", "100000", *out, *TINY],
                   "nope.json")
    monkeypatch.setenv("RAY_ADDRESS", "127.0.0.1:9")
    pytest.importorskip("ray")
    one_line_error(capsys, ["search", good, "linear", "--budget", "100000", "--backend", "ray", *out, *TINY],
                   "no Ray cluster answers at RAY_ADDRESS='127.0.0.1:9'")
