"""What Wang et al. 2024 (Front. Neurosci. 18:1325062) report, as data, with where each figure comes from.

Table 1 of the paper ("The performance comparisons in Mujoco RL") gives, per task, the final reward
(mean +- std over n = 10 seeds) of NET-46, NET-Rand ("Random"), an MLP and an LSTM, the rule that
trained each row (the SNNs by its search rule, ARS; the MLP by PPO, Schulman et al. 2017; the LSTM
by BPTT) and the network sparsity (61% for both SNNs, 0 for the ANNs). All 16 cells ship in
``data/wang2024_table1.csv`` (task names as the paper's: ``MountainCar`` is the continuous mountain
car), read into :data:`TABLE1`. NET-31 and NET-49 have no cells (the paper shows them in Figure 5
only). A comparison with a cell is made only between runs trained by the same rule
(:attr:`PaperScore.rule`).

The claims the paper makes in words about NET-46 (Sections 4.2-4.4, Figure 5, Table 1) ship in
``data/wang2024_claims.csv``, read into :data:`CLAIMS`: NET-46 above NET-31 and NET-49 on every task
(Figure 5, no p-values), above NET-Rand (Table 1) and, with the paper's P, comparable to the LSTM on
MountainCar (P = 0.94) and above it elsewhere (P = 0.01, 0.12, 0.04), above the MLP (P < 0.01, 0.01,
0.19, 0.15).

The layer and edge counts of the three networks (Figure 3, Section 3.3) are
:data:`atlas.presets.PAPER_COUNTS`; the paper's tasks were gym's mujoco-py ``-v2`` versions
(:data:`PAPER_TASK_SPACES`: observation and action widths of those environments).
"""

from __future__ import annotations

import csv
from dataclasses import dataclass
from importlib.resources import files

REFERENCE = "NET-46"  # the paper's best network: every claim is about it (baselines are sized to it)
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


@dataclass(frozen=True)
class PaperClaim:
    """One claim of the paper about NET-46 against ``rival`` on ``task``: ``relation`` is ``"higher"``
    (NET-46 scores higher) or ``"comparable"``; ``paper_p`` the P the paper states (text, as printed:
    ``"0.01"``, ``"<0.01"``; empty where it states none); ``source`` where the paper says it."""

    task: str
    rival: str
    relation: str
    paper_p: str
    source: str

    def derived_p(self) -> float | None:
        """Where the paper states no P but Table 1 has both cells (NET-46 against NET-Rand): Welch's
        two-sided test on them (:func:`~brain_topokit.study.stats.welch_from_stats`, n = 10 each); else None."""
        a, b = TABLE1.get((self.task, REFERENCE)), TABLE1.get((self.task, self.rival))
        if self.paper_p or a is None or b is None:
            return None
        from brain_topokit.study.stats import welch_from_stats

        return welch_from_stats(a.mean, a.std, a.n, b.mean, b.std, b.n)

    def p_text(self) -> str:
        """The paper's P as the report prints it: as stated, derived (and marked so), or ``"not stated"``."""
        derived = self.derived_p()
        return self.paper_p or (f"{derived:.2g} (Welch on its cells)" if derived is not None else "not stated")

    def paper_significant(self, alpha: float = 0.05) -> bool | None:
        """Whether the paper's P, stated or derived, is below ``alpha`` (None where there is neither)."""
        p = float(self.paper_p.lstrip("<")) if self.paper_p else self.derived_p()
        return None if p is None else p < alpha


def _read_claims() -> tuple[PaperClaim, ...]:
    with (files("brain_topokit.study") / "data" / "wang2024_claims.csv").open(newline="") as fh:
        return tuple(PaperClaim(PAPER_TASK_NAMES.get(r["task"], r["task"]), r["rival"], r["relation"], r["paper_p"],
                                r["source"]) for r in csv.DictReader(fh))


CLAIMS: tuple[PaperClaim, ...] = _read_claims()


def paper_score(task: str, architecture: str) -> PaperScore | None:
    """The paper's Table 1 cell for ``task`` (a paper task name or a gymnasium id) and ``architecture``."""
    return TABLE1.get((paper_task(task), architecture))


def paper_task(task: str) -> str:
    """The paper's task name of a gymnasium id (``HalfCheetah-v4`` -> ``HalfCheetah``)."""
    return task.split("-v")[0]
