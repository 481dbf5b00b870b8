"""What Wang et al. 2024 (Front. Neurosci. 18:1325062) report, as data, with where each figure comes from.

Table 1 of the paper gives, per task, the final reward (mean +- std over n = 10 seeds) of NET-31,
NET-46, NET-49, NET-Rand, MLP and LSTM, and each network's sparsity. Only the figures we could
cite are shipped: the stored copies of the paper available while writing this (Frontiers' page,
abstract only) did not include the table's body, so :data:`TABLE1` holds the one value quoted in
the project's issue tracker (HalfCheetah, NET-46). Every other cell is *absent*, never guessed:
the report prints "n/a" there. Add a value with its source to :data:`TABLE1` to have the report
compare against it.

The layer and edge counts of the three networks (Figure 3, Section 3.3) are
:data:`atlas.presets.PAPER_COUNTS`; the paper's tasks were gym's mujoco-py ``-v2`` versions
(:data:`PAPER_TASK_SPACES`: observation and action widths of those environments).
"""

from __future__ import annotations

from dataclasses import dataclass

PAPER_N_SEEDS = 10  # Wang et al. 2024, Section 4.1: every score is over 10 random seeds
PAPER_STEPS = 300_000
PAPER_EVAL_EVERY = 10_000
PAPER_EVAL_EPISODES = 10


@dataclass(frozen=True)
class PaperScore:
    """One Table 1 cell: mean +- std of the final reward over ``n`` seeds, and where it was read."""

    mean: float
    std: float
    n: int = PAPER_N_SEEDS
    source: str = ""


TABLE1: dict[tuple[str, str], PaperScore] = {  # (paper task, architecture) -> score
    ("HalfCheetah", "NET-46"): PaperScore(2468.18, 962.36, source="Table 1, as quoted in the project's issues 6 "
                                                                   "and 8"),
}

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
