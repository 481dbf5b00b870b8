"""Table 1's efficiency columns from job records: the rebuilt policies are the trained ones (their
evaluation replays bit for bit), the cache is reused, and the report shows the columns. The records are
trained here, at a tiny budget, by the code under test (a copy of the committed study's records would
go stale whenever a shipped default changes)."""

from __future__ import annotations

import dataclasses
import importlib.util
import shutil

import numpy as np
import pytest

from topokit.errors import ConstraintError

from brain_topokit.study import efficiency
from brain_topokit.study.grid import paper_grid
from brain_topokit.study.report import collect, table1, write_report
from brain_topokit.study.run import read_job_record, record_path, run_study
from snn import play, sb3_layer_macs

TASK = "MountainCarContinuous-v0"
pytestmark = [pytest.mark.filterwarnings("ignore::snn.errors.FewUpdatesWarning"),   # a tiny budget, on purpose
              pytest.mark.filterwarnings("ignore:You have specified a mini-batch size:UserWarning")]
HAS_SB3 = importlib.util.find_spec("stable_baselines3") is not None   # the MLP-PPO row needs the baselines extra
ARCHITECTURES = ["NET-46", "MLP-ARS"] + (["MLP-PPO"] if HAS_SB3 else [])


@pytest.fixture(scope="module")
def grid():
    return paper_grid(seeds=1, tasks=[TASK], architectures=ARCHITECTURES, steps=6000, eval_every=3000,
                      max_episode_steps=250)


@pytest.fixture(scope="module")
def trained(grid, tmp_path_factory):
    """Seed 0 of each row, trained for 6000 steps of 250-step episodes: at least one ARS update, so the
    record's parameters are not the initial ones (its final evaluation: the paper's 10 episodes)."""
    out = tmp_path_factory.mktemp("trained")
    records = run_study(grid, out, progress=False).records
    assert all(r.status == "done" for r in records)
    assert all(r.result.iterations >= 1 for r in records if r.job.architecture != "MLP-PPO")
    return out


@pytest.fixture
def study(trained, tmp_path):
    """The trained records in a study folder of the test's own (the tests write caches and reports)."""
    shutil.copytree(trained / "jobs", tmp_path / "jobs")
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
    net46, mlp = (counts[j] for j in grid.jobs()[:2])
    assert net46.steps > 0 and net46.synops_per_step > 0 and len(net46.returns) == efficiency.EPISODES
    hidden = results.records[1].result.config["policy"]["hidden"]
    assert mlp.synops_per_step == 0 and mlp.macs_per_step == hidden * 2 + 1 * hidden   # W1: h x 2, W2: 1 x h

    def no_counting(*args):
        raise AssertionError("counted again instead of read from the cache")

    monkeypatch.setattr(efficiency, "job_efficiency", no_counting)
    again = efficiency.study_efficiency(results, cache, progress=False)
    assert {j: e.to_dict() for j, e in again.items()} == {j: e.to_dict() for j, e in counts.items()}
    frame = table1(results, again).set_index("architecture")
    assert frame.loc["NET-46", "energy_per_step_nj"] == pytest.approx(
        (0.9 * net46.synops_per_step + 4.6 * net46.macs_per_step) / 1000)
    assert frame.loc["MLP-ARS", "spikes_per_step"] == 0 and np.isfinite(frame.loc["MLP-ARS", "macs_per_step"])
    monkeypatch.setattr(efficiency, "EPISODES", efficiency.EPISODES + 1)   # another count: the cache is stale
    with pytest.raises(AssertionError, match="counted again"):
        efficiency.study_efficiency(results, cache, progress=False)


def test_the_report_shows_the_columns_and_the_comparison(grid, study):
    text = write_report(grid, study, motifs=False).read_text()
    assert "## Efficiency: operations and energy per environment step" in text
    assert "| task | architecture | rule | final_reward | spikes_per_step | synops_per_step | macs_per_step |" in text
    assert f"- {TASK}: NET-46 reaches" in text and "MLP-ARS" in text and "Horowitz" in text
    assert (study / "report" / "efficiency.json").is_file()


@pytest.mark.skipif(not HAS_SB3, reason="the MLP-PPO row needs the baselines extra (stable-baselines3)")
def test_a_ppo_row_counts_its_layers_without_spikes(grid, study):
    results = collect(grid, study)
    ppo = efficiency.study_efficiency(results, study / "efficiency.json", progress=False)[grid.jobs()[2]]
    config = results.records[2].result.config["policy"]
    assert ppo.macs_per_step == sum(sb3_layer_macs(config, 2, 1).values()) > 0
    assert table1(results, {grid.jobs()[2]: ppo}).set_index("architecture").loc["MLP-PPO", "spikes_per_step"] == 0
