"""What a tuned setting did on the report's seeds: report runs beside Table 1's row, paired by seed, against
a hand computation of the paired t-test."""

from __future__ import annotations

import json
import shutil
from dataclasses import replace

import numpy as np
import pytest
from scipy.stats import t as t_distribution

from brain_topokit.study.carry_over import carry_over, carry_over_markdown
from brain_topokit.study.grid import paper_grid
from brain_topokit.study.report import collect
from brain_topokit.study.run import run_study
from tests.support.study_fakes import fake_final, fake_result, fake_runner

TINY = dict(steps=400, eval_every=200, eval_episodes=2, max_episode_steps=100)
TASK = "HalfCheetah-v4"


def better_by_seed(job, grid, cache_dir, *, workers=1, progress=False):
    """The report runs: Table 1's fake reward plus the seed (so the paired differences are 0, 1, 2)."""
    result = fake_result(job, grid)
    return replace(result, eval_mean=result.eval_mean + np.linspace(0, job.seed, len(result.eval_mean)))


def test_report_runs_beside_table1_with_a_paired_t(tmp_path):
    grid = paper_grid(seeds=3, tasks=["HalfCheetah"], architectures=["NET-46", "NET-Rand"], **TINY)
    run_study(grid, tmp_path / "study", runner=fake_runner, progress=False)
    plan = tmp_path / "study" / "tuning"
    run_study(paper_grid(seeds=3, tasks=["HalfCheetah"], architectures=["NET-46"], **TINY), tmp_path / "scratch",
              runner=better_by_seed, progress=False)
    run_study(paper_grid(seeds=2, tasks=["HalfCheetah"], architectures=["NET-Rand"], **TINY), tmp_path / "same",
              runner=fake_runner, progress=False)
    for source in ("scratch", "same"):
        shutil.copytree(tmp_path / source / "jobs", plan / "report_runs", dirs_exist_ok=True)
    (plan / TASK).mkdir(parents=True)
    (plan / TASK / "NET-46.json").write_text(json.dumps({"best": {"trial": 7, "value": 123.5}}))

    rows = {r["row"]: r for r in carry_over(plan, collect(grid, tmp_path / "study"))}
    net46 = rows["NET-46"]
    table1 = np.array([fake_final(j) for j in grid.jobs() if j.architecture == "NET-46"])
    assert (net46["best_trial"], net46["tuning_value"], net46["n"]) == (7, 123.5, 3)
    assert net46["table1_mean"] == pytest.approx(table1.mean())
    assert net46["difference"] == pytest.approx(1.0) and net46["report_mean"] == pytest.approx(table1.mean() + 1)
    t = 1.0 / (1.0 / np.sqrt(3))          # differences 0, 1, 2: mean 1, sd 1
    assert net46["p_paired"] == pytest.approx(2 * t_distribution.sf(t, df=2))
    assert rows["NET-Rand"]["n"] == 2 and rows["NET-Rand"]["p_paired"] is None   # the same runs: no test
    assert rows["NET-Rand"]["tuning_value"] is None                               # no summary for it
    text = carry_over_markdown(plan, collect(grid, tmp_path / "study"))
    assert "| HalfCheetah-v4 | NET-Rand |" in text and "the same runs" in text
    assert carry_over_markdown(tmp_path / "no-plan", collect(grid, tmp_path / "study")) == ""
