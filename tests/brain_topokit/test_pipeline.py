"""``topokit pipeline`` and ``topokit select`` end to end through the CLI entry point."""

import re

import numpy as np
import pandas as pd
import pytest

from brain_topokit import pipeline
from brain_topokit.cli.main import main


def sections(report: str) -> list[str]:
    return re.findall(r"^## (.+)$", report, flags=re.M)


@pytest.fixture(scope="module")
def pipeline_out(tmp_path_factory):
    out = tmp_path_factory.mktemp("pipeline")
    assert main(["pipeline", "--out", str(out), "--heights", "0.75", "0.8", "0.85", "--nulls", "20", "--top", "5",
                 "--score-steps", "1000", "--score-seeds", "1", "--score-eval-episodes", "1"]) == 0
    return out


def test_report_has_every_stage_and_its_files(pipeline_out):
    report = (pipeline_out / "report.md").read_text()
    assert sections(report) == ["Connectome", "Link communities (Figure 2)", "Selected candidates (Figure 3 style)",
                                "The paper's networks and NET-Rand", "Motif profiles", "Reinforcement-learning scores"]
    linked = re.findall(r"\]\(([^)]+)\)", report)
    assert linked and all((pipeline_out / f).is_file() for f in linked)
    assert all((pipeline_out / f).read_bytes()[:4] == b"\x89PNG" for f in linked if f.endswith(".png"))
    assert "213 regions, 16954 edges" in report  # the shipped matrix: 16,954 non-zero cells


def test_presets_table_matches_the_raw_authors_files(pipeline_out):
    table = pd.read_csv(pipeline_out / "presets.csv").set_index("network")
    assert table.loc["NET-46 (authors)", "n_edges"] == 720  # rows of Halfcheetah_46_edges.csv
    assert table.loc["NET-46 (authors trained)", "n_edges"] == 802 == table.loc["NET-46 (authors trained)", "paper_edges"]
    assert list(table.loc[["NET-31", "NET-46", "NET-49"], "paper_edges"]) == [450, 802, 904]
    rand = table.loc["NET-Rand (erdos_renyi, of NET-46)"]
    assert rand.n_edges == table.loc["NET-46", "n_edges"] and rand.n_input == 8 and rand.n_motor == 2


def test_candidates_folder_and_overlap(pipeline_out):
    summary = pd.read_csv(pipeline_out / "candidates" / "summary.csv")
    assert 1 <= len(summary) <= 5 and summary.n_nodes.between(30, 60).all()
    assert summary.connectedness.between(10, 40).all() and (summary.n_motor >= 1).all()
    overlap = pd.read_csv(pipeline_out / "overlap_with_presets.csv")
    assert set(overlap.reference) == {"NET-31", "NET-46", "NET-49", "NET-46 (authors)", "NET-46 (authors trained)"}
    assert overlap.region_jaccard.between(0, 1).all()


def test_a_stage_can_be_appended_and_an_interrupted_run_keeps_its_report(tmp_path, monkeypatch):
    def score(run):
        run.section("Scores", f"{len(run.data['references'])} networks scored")

    def interrupt(run):
        raise KeyboardInterrupt

    stages = [s for s in pipeline.STAGES if s[0] in ("connectome", "presets and NET-Rand")]
    monkeypatch.setattr(pipeline, "STAGES", [*stages, ("score", score), ("boom", interrupt)])
    assert main(["pipeline", "--out", str(tmp_path)]) == 130
    report = (tmp_path / "report.md").read_text()
    assert sections(report) == ["Connectome", "The paper's networks and NET-Rand", "Scores"]
    assert "7 networks scored" in report


def test_select_bad_input_is_reported(tmp_path, capsys):
    w = np.array([[0, 1.0, 2.0], [1.0, 0, 1.0], [3.0, 1.0, 0]])
    (tmp_path / "g.csv").write_text(",a,b,c\n" + "\n".join(f"{n}," + ",".join(map(str, r)) for n, r in zip("abc", w)))
    (tmp_path / "roles.csv").write_text("node,role\na,sensory\nb,memory\nc,other\n")
    assert main(["select", str(tmp_path / "g.csv"), "--roles", str(tmp_path / "roles.csv"), "--out", str(tmp_path / "o")]) == 2
    assert "no motor region" in capsys.readouterr().err
    assert main(["select", str(tmp_path / "g.csv"), "--roles", str(tmp_path / "nope.csv"), "--out", str(tmp_path / "o")]) == 2
    assert "no such roles file" in capsys.readouterr().err
    (tmp_path / "roles.csv").write_text("node,role\na,sensory\nb,memroy\nc,motor\n")
    assert main(["select", str(tmp_path / "g.csv"), "--roles", str(tmp_path / "roles.csv"), "--out", str(tmp_path / "o")]) == 2
    assert "unknown role 'memroy'" in capsys.readouterr().err


def test_select_impossible_rules_name_the_rule(tmp_path, capsys):
    assert main(["select", "--n-nodes", "500", "600", "--heights", "0.8", "--out", str(tmp_path)]) == 2
    assert "rule 'n_nodes' removed the last" in capsys.readouterr().err


def test_select_writes_the_candidates_folder(tmp_path, capsys):
    from topokit import LayeredGraph

    out = tmp_path / "cands"
    assert main(["select", "--heights", "0.65", "0.7", "--top", "3", "--out", str(out)]) == 0
    summary = pd.read_csv(out / "summary.csv")
    assert list(summary["rank"]) == [1, 2, 3] and list(summary.n_links) == sorted(summary.n_links, reverse=True)
    for name in summary.name:
        lg = LayeredGraph.load(out / f"{name}.json")
        assert LayeredGraph.load(out / f"{name}.graphml").edge_set() == lg.edge_set()
        assert (out / f"{name}.png").stat().st_size > 10_000
    rules = pd.read_csv(out / "rules.csv")
    assert (rules.remaining.diff().dropna() <= 0).all() and list(rules.rule[:2]) == ["n_nodes", "min_sensory"]
    assert (rules.remaining.shift(1).fillna(rules.remaining[0] + rules.removed[0]) - rules.remaining == rules.removed).all()
    assert set(pd.read_csv(out / "overlap_with_presets.csv").reference) >= {"NET-31", "NET-46", "NET-49"}
    assert "best overlap with the paper's networks" in capsys.readouterr().out
