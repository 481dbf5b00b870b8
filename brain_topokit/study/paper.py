"""What Wang et al. 2024 (Front. Neurosci. 18:1325062) report, as data, with where each figure comes from.

Table 1 of the paper ("The performance comparisons in Mujoco RL") gives, per task, the final reward
(mean +- std over n = 10 seeds) of NET-46, NET-Rand ("Random"), an MLP and an LSTM, the rule that
trained each row (the SNNs by its search rule, ARS; the MLP by PPO, Schulman et al. 2017; the LSTM
by BPTT) and the network sparsity (61% for both SNNs, 0 for the ANNs). All 16 cells ship in
``data/wang2024_table1.csv`` (task names as the paper's: ``MountainCar`` is the continuous mountain
car), read into :data:`TABLE1`. NET-31 and NET-49 have no cells (the paper shows them in Figure 5
only). A comparison with a cell is made only between runs trained by the same rule
(:attr:`PaperScore.rule`).

The layer and edge counts of the three networks (Figure 3, Section 3.3) are
:data:`atlas.presets.PAPER_COUNTS`; the paper's tasks were gym's mujoco-py ``-v2`` versions
(:data:`PAPER_TASK_SPACES`: observation and action widths of those environments).
"""

from __future__ import annotations

import csv
from dataclasses import dataclass
from importlib.resources import files

PAPER_N_SEEDS = 10  # Wang et al. 2024, Section 4.1: every score is over 10 random seeds
PAPER_STEPS = 300_000
PAPER_EVAL_EVERY = 10_000
PAPER_EVAL_EPISODES = 10


@dataclass(frozen=True)
class PaperScore:
    """One Table 1 cell: mean +- std of the final reward over ``n`` seeds, the rule that trained it,
    the network's sparsity, and where it was read."""

    mean: float
    std: float
    rule: str
    sparsity: float
    n: int = PAPER_N_SEEDS
    source: str = "Wang et al. 2024, Table 1"


PAPER_TASK_NAMES = {"MountainCar": "MountainCarContinuous"}  # the table's names -> the study's


def _read_table1() -> dict[tuple[str, str], PaperScore]:
    with (files("brain_topokit.study") / "data" / "wang2024_table1.csv").open(newline="") as fh:
        rows = list(csv.DictReader(fh))
    return {(PAPER_TASK_NAMES.get(r["task"], r["task"]), r["architecture"]):
            PaperScore(float(r["mean"]), float(r["std"]), r["rule"], float(r["network_sparsity"])) for r in rows}


TABLE1: dict[tuple[str, str], PaperScore] = _read_table1()  # (paper task, architecture) -> the cell

# The paper's environments (gym + mujoco-py, -v2): (observation width, action width).
PAPER_TASK_SPACES = {
    "MountainCarContinuous": ("MountainCarContinuous-v0", 2, 1),
    "HalfCheetah": ("HalfCheetah-v2", 17, 6),
    "Humanoid": ("Humanoid-v2", 376, 17),
    "HumanoidStandup": ("HumanoidStandup-v2", 376, 17),
}


def paper_score(task: str, architecture: str) -> PaperScore | None:
    """The paper's Table 1 cell for ``task`` (a paper task name or a gymnasium id) and ``architecture``."""
    return TABLE1.get((paper_task(task), architecture))


def paper_task(task: str) -> str:
    """The paper's task name of a gymnasium id (``HalfCheetah-v4`` -> ``HalfCheetah``)."""
    return task.split("-v")[0]
