"""brain_topokit.families / ``topokit variance`` (issue 32): the three families of a brain topology, a
tiny end-to-end run (records, the output contract, resumption, the report regenerated from the records
alone), the core-hour estimate by hand, and bad options as one-line errors."""

from __future__ import annotations

import json
import re

import numpy as np
import pandas as pd
import pytest

from topokit.files import read_checked_json

from atlas import presets
from brain_topokit import families
from brain_topokit.cli.main import main
from brain_topokit.study.grid import Job
from brain_topokit.study.run import JobRecord

# 2 brain topologies x 3 families x 2 seeds = 12 jobs of 2,000 steps, episodes of 25 steps; the final
# evaluation has as many episodes as each training evaluation, so its mean must be the training's last one
TINY = ["variance", "--tasks", "MountainCarContinuous-v0", "--brain", "net31", "net46", "--seeds", "2", "--steps", "2000",
        "--eval-every", "1000", "--eval-episodes", "2", "--final-episodes", "2", "--max-episode-steps", "25",
        "--directions", "2", "--top-directions", "1", "--draws", "30", "--quiet"]


def test_the_families_of_a_brain_topology():
    net31 = presets.net31()
    found = families.family_topologies({"NET-31": net31})
    assert {n: f for n, (f, _) in found.items()} == {"NET-31": "brain", "NET-31 degree": "degree",
                                                     "NET-31 uniform": "uniform"}
    degree, uniform = found["NET-31 degree"][1], found["NET-31 uniform"][1]
    n = net31.n_nodes

    def degrees(g):
        keep = g.sources != g.targets
        return (np.bincount(g.sources[keep], minlength=n).tolist(), np.bincount(g.targets[keep], minlength=n).tolist())

    for g in (degree, uniform):
        assert g.layers == net31.layers and g.n_edges == net31.n_edges
        assert {(s, t) for s, t in zip(g.sources, g.targets)} != {(s, t) for s, t in zip(net31.sources, net31.targets)}
    assert degrees(degree) == degrees(net31) and degrees(uniform) != degrees(net31)


def test_core_hours_by_hand():
    jobs = [Job("MountainCarContinuous-v0", "a", 0)] * 981 + [Job("HalfCheetah-v4", "a", 0)] * 981 + \
        [Job("Humanoid-v4", "a", 0)] * 360
    assert families.core_hours(jobs) == pytest.approx((981 * 31.1 + 981 * 60.1 + 360 * 229.2) / 3600)
    assert families.core_hours([Job("Pendulum-v1", "a", 0)]) is None
    # measured on this machine's records: the median per task with at least 5 of them, else NET-46's
    records = [JobRecord(Job("MountainCarContinuous-v0", "a", 0), "done", w) for w in (10, 20, 15, 16, 90)] + \
        [JobRecord(Job("HalfCheetah-v4", "a", 0), "done", 1.0)]
    measured = families.measured_seconds_per_job(records)
    assert measured == {"MountainCarContinuous-v0": 16.0}
    assert families.core_hours(jobs, measured) == pytest.approx((981 * 16.0 + 981 * 60.1 + 360 * 229.2) / 3600)
    assert families.core_hours([Job("Pendulum-v1", "a", 0)], {"Pendulum-v1": 36.0}) == pytest.approx(0.01)


def test_a_tiny_run_end_to_end_resumes_and_reports_from_the_records(tmp_path, capsys, monkeypatch):
    out = tmp_path / "out"
    assert main([*TINY, "--out", str(out)]) == 0
    printed = capsys.readouterr().out
    # none recorded yet: 12 jobs at NET-46's 31.1 s on MountainCar
    assert "= 12 jobs, 0 with a current record in --out; the other 12 take about 0.1 core-hours" in printed
    assert "12 jobs trained now, 12 of 12 done" in printed
    paths = sorted((out / "jobs").glob("*/*/seed*.json"))
    assert len(paths) == 12 and all(p.stat().st_size < 4000 for p in paths)  # small, meant to be committed
    rewards = pd.read_csv(out / "rewards.csv")
    assert list(rewards.columns) == ["task", "topology", "family", "seed", "reward"] and len(rewards) == 12
    assert rewards.groupby("family").topology.nunique().to_dict() == {"brain": 2, "degree": 2, "uniform": 2}
    assert all(seeds == [0, 1] for seeds in rewards.groupby("topology").seed.apply(sorted))  # paired seeds
    for path in paths:
        record = read_checked_json(path)
        result = record["result"]
        assert record["status"] == "done" and record["reward"] == pytest.approx(np.mean(record["final_returns"]))
        assert record["reward"] == pytest.approx(result["eval_mean"][-1], abs=1e-12)  # the training's own evaluation
        assert result["eval_steps"][0] == 0 and result["theta"] is None and record["versions"]["algorithm"] >= 1
    variance = json.loads((out / "variance.json").read_text())
    assert set(variance["MountainCarContinuous-v0"]) == set(families.VARIANCE_KEYS)
    assert variance["MountainCarContinuous-v0"]["n_topologies"] == 6
    report = (out / "report.md").read_text()
    assert re.search(r"topology explains \d+% \(95% CI \d+-\d+%\) of the reward variance; brain-derived minus "
                     r"degree-preserving: \S+ \(95% CI \S+ to \S+\)", report)
    assert "![performance profiles](profiles.png)" in report and (out / "profiles.png").stat().st_size > 0
    features = pd.read_csv(out / "features.csv")  # the structure regression's features, one row per topology
    assert sorted(features.topology) == sorted(rewards.topology.unique())
    assert "## Structure -> reward at this budget" in report
    assert set(pd.read_csv(out / "fit.csv").n_jobs) == {12}

    def no_training(item):
        raise AssertionError(f"{item[0]} was trained again")

    trains = families.run_job
    monkeypatch.setattr(families, "run_job", no_training)
    assert main([*TINY, "--out", str(out)]) == 0
    printed = capsys.readouterr().out
    assert "= 12 jobs, 12 with a current record in --out\n" in printed and "0 jobs trained now, 12 of 12 done" in printed

    capsys.readouterr()
    assert main([*TINY, "--steps", "3000", "--out", str(out)]) == 2  # another setting into the same folder
    assert "other settings" in capsys.readouterr().err

    for name in ("rewards.csv", "variance.json", "report.md", "profiles.png"):
        (out / name).unlink()
    assert main(["variance", "--out", str(out), "--report-only", "--draws", "30"]) == 0  # the records alone
    assert pd.read_csv(out / "rewards.csv").equals(rewards)
    assert json.loads((out / "variance.json").read_text()) == variance

    # the default TINY's flags leave (step size, noise) changed: the folder continues under the same flags,
    # with a warning; its records are stale, set aside and trained again
    from dataclasses import replace

    from snn import tasks

    task = tasks.TASKS["MountainCarContinuous-v0"]
    snn_default = task.ars_for("snn")
    monkeypatch.setitem(tasks.TASKS, task.name, replace(task, family_ars={
        **task.family_ars, "snn": replace(snn_default, noise=snn_default.noise / 2)}))
    monkeypatch.setattr(families, "run_job", trains)
    with pytest.warns(UserWarning, match=r"default of MountainCarContinuous-v0 changed"), \
            pytest.warns(UserWarning, match=r"12 records in .* set aside as \*\.stale"):
        assert main([*TINY, "--out", str(out)]) == 0
    printed = capsys.readouterr().out
    assert "= 12 jobs, 0 with a current record in --out (12 more trained under an older configuration: set aside " \
        "and trained again)" in printed and "12 jobs trained now, 12 of 12 done" in printed
    assert json.loads((out / "settings.json").read_text())["ars_snn"][task.name]["noise"] == snn_default.noise / 2
    capsys.readouterr()
    assert main([*TINY, "--top-directions", "2", "--out", str(out)]) == 2  # another ARS flag: refused
    assert "ars_overrides differ" in capsys.readouterr().err


@pytest.mark.parametrize("argv, message", [
    (["--seeds", "1"], "--seeds must be 2 or more"),
    (["--final-episodes", "0"], "--final-episodes must be 1 or more"),
    (["--brain", "linear"], "is a baseline, not a topology"),
    (["--brain", "net46", "--select-top", "3"], "give one"),
    (["--tasks", "NoSuchTask-v0"], "NoSuchTask-v0"),
    (["--draws", "5"], "--draws must be 20 or more"),
    (["--report-only"], "holds no finished job"),
])
def test_bad_options_are_one_line_errors(tmp_path, capsys, argv, message):
    assert main(["variance", "--brain", "net46", "--out", str(tmp_path / "o"), *argv]) == 2
    err = capsys.readouterr().err
    assert message in err and err.count("\n") == 1 and "Traceback" not in err


def test_the_feature_regression_finds_a_planted_motif_effect(tmp_path):
    """Rewards that rise with motif 5's credible frequency: the report's regression says motif 5 helps."""
    from brain_topokit.structure import FEATURES

    rng = np.random.default_rng(3)
    names = [f"t{i}" for i in range(24)]
    feats = pd.DataFrame({"topology": names, **{c: rng.normal(size=24) for c in FEATURES}})
    feats.to_csv(tmp_path / "features.csv", index=False)
    motif5 = feats.set_index("topology").motif5
    frame = pd.DataFrame([{"task": "T", "topology": n, "family": ("brain", "degree", "uniform")[i % 3], "seed": s,
                           "reward": 2.0 * motif5[n] + rng.normal(0, 0.5)} for i, n in enumerate(names) for s in range(3)])
    lines = families.feature_regression_lines(frame, tmp_path, permutations=500)
    assert any("T: motif 5 helps" in line and "agrees in sign" in line and ": significant" in line for line in lines)
    fitted = pd.read_csv(tmp_path / "fit.csv").set_index("feature")
    assert fitted.loc["motif5", "slope_sd"] > 0.8 and fitted.loc["motif5", "n_jobs"] == 72
    (tmp_path / "features.csv").unlink()
    assert families.feature_regression_lines(frame, tmp_path) == []  # no features file: no section


def test_the_feature_table_computes_each_topology_once(tmp_path, monkeypatch):
    from brain_topokit import structure

    calls = []
    monkeypatch.setattr(structure, "features", lambda g: calls.append(g.name) or {"density": 0.5})
    net31, net46 = presets.net31(), presets.net46()
    first = structure.feature_table({"a": net31}, tmp_path / "f.csv")
    both = structure.feature_table({"a": net31, "b": net46}, tmp_path / "f.csv")
    assert calls == [net31.name, net46.name] and list(first.topology) == ["a"] and list(both.topology) == ["a", "b"]
    assert list(pd.read_csv(tmp_path / "f.csv").topology) == ["a", "b"]


def test_a_changed_default_sets_the_old_records_aside_with_one_warning(tmp_path, monkeypatch):
    """After a task's SNN default changed, the state counts the old records as stale (not current), the run
    moves them aside as ``*.stale`` with one warning and trains exactly those jobs again."""
    from dataclasses import replace

    from snn import tasks
    from snn.tasks import Protocol

    design = families.FamilyDesign(families.family_topologies({"NET-31": presets.net31()}), ("MountainCarContinuous-v0",),
                                   (0, 1), Protocol(steps=1200, eval_every=600, eval_episodes=1, max_episode_steps=25),
                                   final_episodes=1, ars=(("n_directions", 2), ("top_directions", 1)))
    assert families.run_design(design, tmp_path, progress=False)["trained"] == 6
    state = families.design_state(design, tmp_path)
    assert (state.total, state.current, state.stale, len(state.done)) == (6, 6, (), 6)

    task = tasks.TASKS["MountainCarContinuous-v0"]
    snn_default = task.ars_for("snn")
    monkeypatch.setitem(tasks.TASKS, task.name, replace(task, family_ars={
        **task.family_ars, "snn": replace(snn_default, step_size=snn_default.step_size / 2)}))
    state = families.design_state(design, tmp_path)
    assert (state.current, len(state.stale), len(state.done)) == (0, 6, 6)
    assert sorted(p.parent.name for p in state.stale) == sorted(["NET-31", "NET-31_degree", "NET-31_uniform"] * 2)
    with pytest.warns(UserWarning) as caught:
        assert families.run_design(design, tmp_path, state=state, progress=False)["trained"] == 6
    assert [str(w.message) for w in caught if "*.stale" in str(w.message)] == [
        f"6 records in {tmp_path / 'jobs'} were trained under another configuration than their jobs have now (a default "
        "or the code changed): set aside as *.stale, those jobs train again"]
    assert len(list(tmp_path.rglob("*.stale"))) == 6
    assert families.design_state(design, tmp_path).current == 6
    steps = {read_checked_json(p)["result"]["config"]["ars"]["step_size"] for p in (tmp_path / "jobs").rglob("seed*.json")}
    assert steps == {snn_default.step_size / 2}
