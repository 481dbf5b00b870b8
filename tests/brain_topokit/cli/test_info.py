"""``topokit info`` against the numbers published with the data (../shared/data/README.md)."""

from __future__ import annotations

import contextlib
import io
import json

import pytest

from brain_topokit.cli.main import main


@pytest.fixture(scope="module")
def summary():
    out = io.StringIO()
    with contextlib.redirect_stdout(out):
        assert main(["info", "--json", "--top", "5", "--min-weight", "0.1"]) == 0
    return json.loads(out.getvalue())


def test_region_counts(summary):
    regions = summary["regions"]
    assert regions["total"]["total"] == 213
    assert regions["Isocortex"]["total"] == 38 and regions["TH"]["total"] == 35 and regions["MY"]["total"] == 25
    assert sum(regions["total"][r] for r in ("sensory", "memory", "motor", "other")) == 213


def test_edge_rules(summary):
    rules = {r["edge rule"]: r for r in summary["edge_rules"]}
    assert rules["all non-zero cells"]["ipsi_edges"] == 16_954
    assert rules["all non-zero cells"]["contra_edges"] == 15_868
    assert rules["all non-zero cells"]["ipsi_density"] == pytest.approx(16_954 / 213**2)
    assert rules["p < 0.05"]["ipsi_edges"] == 3_123 and rules["p < 0.05"]["contra_edges"] == 2_451
    assert set(rules) == {"all non-zero cells", "p < 0.05", "weight >= 0.1"}


def test_strongest(summary):
    top = summary["strongest"]
    assert len(top) == 5
    assert [t["weight"] for t in top] == sorted((t["weight"] for t in top), reverse=True)
    assert top[0]["weight"] == pytest.approx(20.42, abs=0.005)  # W_ipsi max, data README
    contra = [t for t in top if t["hemisphere"] == "contra"]
    assert contra[0]["weight"] == pytest.approx(9.49, abs=0.005)  # W_contra max, data README
    assert all(t["source"] != t["target"] for t in top)


def test_text_output_and_errors(capsys):
    assert main(["info"]) == 0
    text = capsys.readouterr().out
    assert "Regions per major division and role" in text and "16954" in text and "FRP" in text
    assert main(["info", "--alpha", "2"]) == 2
    assert "alpha must be a number > 0 and <= 1, got 2" in capsys.readouterr().err


def test_help_lists_info():
    import subprocess
    import sys

    out = subprocess.run([sys.executable, "-m", "brain_topokit.cli.main", "--help"], capture_output=True, text=True,
                         check=True).stdout
    assert "usage: topokit" in out and "info" in out
    out = subprocess.run([sys.executable, "-m", "brain_topokit.cli.main", "info", "--help"], capture_output=True,
                         text=True, check=True).stdout
    assert "--alpha" in out and "--min-weight" in out and "--json" in out


def test_negative_top_is_a_constraint_error():
    from topokit.errors import ConstraintError

    from atlas.summary import summarize

    with pytest.raises(ConstraintError, match="top must be a whole number >= 0, got -1"):
        summarize(top=-1)
