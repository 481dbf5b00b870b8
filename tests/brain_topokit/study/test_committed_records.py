"""The committed study's records replay bit for bit with this code: a trained NET-46's final evaluation,
rebuilt from its record (parameters, normaliser, configuration), gives the rewards the record holds.
A record trained under another configuration than the job has now (a default changed since) is not
current; then the study rows are to be rerun, and the test says so instead of judging the code."""

from __future__ import annotations

from pathlib import Path

import pytest

from brain_topokit.study import efficiency
from brain_topokit.study.grid import paper_grid
from brain_topokit.study.run import current_records
from snn import play

STUDY = Path(__file__).resolve().parents[3] / "docs" / "study"


@pytest.mark.parametrize("task", ["MountainCarContinuous-v0", "HalfCheetah-v4"])
def test_a_committed_net46_record_replays_its_final_evaluation_bit_for_bit(task):
    grid = paper_grid(seeds=1, tasks=[task], architectures=["NET-46"])
    records, stale = current_records(grid, STUDY)
    if not records:
        pytest.skip(f"no current NET-46 {task} record in {STUDY} ({len(stale)} stale): rerun the study rows")
    (record,) = records.values()
    assert play(efficiency.record_policy(record, grid)).mean == record.result.final_mean   # all 10 episodes, exactly
