"""Table 1's efficiency columns from the committed job records: the rebuilt policies are the trained ones
(their evaluation replays bit for bit), the cache is reused, and the report shows the columns."""

from __future__ import annotations

import dataclasses
import shutil
from pathlib import Path

import numpy as np
import pytest

from topokit.errors import ConstraintError

from brain_topokit.study import efficiency
from brain_topokit.study.grid import paper_grid
from brain_topokit.study.report import collect, table1, write_report
from brain_topokit.study.run import read_job_record, record_path
from snn import play, sb3_layer_macs

STUDY = Path(__file__).resolve().parents[3] / "docs" / "study"
TASK = "MountainCarContinuous-v0"
ARCHITECTURES = ["NET-46", "MLP-ARS", "MLP-PPO"]


@pytest.fixture(scope="module")
def grid():
    return paper_grid(seeds=1, tasks=[TASK], architectures=ARCHITECTURES)


@pytest.fixture
def study(grid, tmp_path):
    """Seed 0 of three committed MountainCar records, copied into a study folder of their own."""
    for job in grid.jobs():
        target = record_path(tmp_path, grid, job)
        target.parent.mkdir(parents=True)
        shutil.copy(record_path(STUDY, grid, job), target)
    return tmp_path


# the spiking kernel is ours and bit-reproducible; the MLP's float32 matmul is BLAS's, whose last bits
# depend on the machine that ran it
@pytest.mark.parametrize(("architecture", "rel"), [("NET-46", 0.0), ("MLP-ARS", 1e-9)])
def test_a_rebuilt_policy_replays_its_final_evaluation(grid, study, architecture, rel):
    record = read_job_record(record_path(study, grid, grid.jobs()[ARCHITECTURES.index(architecture)]))
    trained = efficiency.record_policy(record, grid)
    assert play(trained).mean == pytest.approx(record.result.final_mean, rel=rel, abs=0)   # all 10 episodes


def test_a_record_of_another_policy_is_refused(grid, study):
    record = read_job_record(record_path(study, grid, grid.jobs()[0]))
    config = {**record.result.config, "policy": {**record.result.config["policy"], "unfolds": 3}}
    other = dataclasses.replace(record, result=dataclasses.replace(record.result, config=config))
    with pytest.raises(ConstraintError, match="differs from the one its record trained"):
        efficiency.record_policy(other, grid)


def test_counts_are_cached_and_reach_table1(grid, study, monkeypatch):
    results = collect(grid, study)
    cache = study / "efficiency.json"
    counts = efficiency.study_efficiency(results, cache, progress=False)
    assert cache.is_file() and [j.architecture for j in counts] == ARCHITECTURES
    net46, mlp, ppo = (counts[j] for j in grid.jobs())
    assert net46.steps > 0 and net46.synops_per_step > 0 and len(net46.returns) == efficiency.EPISODES
    hidden = results.records[1].result.config["policy"]["hidden"]
    assert mlp.synops_per_step == 0 and mlp.macs_per_step == hidden * 2 + 1 * hidden   # W1: h x 2, W2: 1 x h
    ppo_config = results.records[2].result.config["policy"]
    assert ppo.macs_per_step == sum(sb3_layer_macs(ppo_config, 2, 1).values())

    def no_counting(*args):
        raise AssertionError("counted again instead of read from the cache")

    monkeypatch.setattr(efficiency, "job_efficiency", no_counting)
    again = efficiency.study_efficiency(results, cache, progress=False)
    assert {j: e.to_dict() for j, e in again.items()} == {j: e.to_dict() for j, e in counts.items()}
    frame = table1(results, again).set_index("architecture")
    assert frame.loc["NET-46", "energy_per_step_nj"] == pytest.approx(
        (0.9 * net46.synops_per_step + 4.6 * net46.macs_per_step) / 1000)
    assert frame.loc["MLP-PPO", "spikes_per_step"] == 0 and np.isfinite(frame.loc["MLP-ARS", "macs_per_step"])
    monkeypatch.setattr(efficiency, "EPISODES", efficiency.EPISODES + 1)   # another count: the cache is stale
    with pytest.raises(AssertionError, match="counted again"):
        efficiency.study_efficiency(results, cache, progress=False)


def test_the_report_shows_the_columns_and_the_comparison(grid, study):
    text = write_report(grid, study, motifs=False).read_text()
    assert "## Efficiency: operations and energy per environment step" in text
    assert "| task | architecture | rule | final_reward | spikes_per_step | synops_per_step | macs_per_step |" in text
    assert f"- {TASK}: NET-46 reaches" in text and "MLP-ARS" in text and "Horowitz" in text
    assert (study / "report" / "efficiency.json").is_file()
