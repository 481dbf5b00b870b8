"""Race candidates by reward: spend seeds where they decide something. Sequential halving
(Karnin, Koren & Somekh 2013) is the budget schedule; paired tests drop clear losers early and say
whether the winner is separated, in the spirit of F-Race (Birattari et al. 2002).

Rounds. Every surviving candidate is trained on the same seeds (paired comparisons: seed ``s`` of
every candidate is one job each). Round 1 gives every candidate ``min_seeds`` seeds; each later round
gives every survivor ``max(1, left / ceil(log2 survivors) / survivors)`` more (``left``: the budget
not yet spent, in jobs), so what is left is spread over the halvings still to come; a round that
cannot give every survivor one more seed is not started.

After each round, with ``alpha = (1 - confidence) / R``, ``R = ceil(log2 K)`` the planned halvings
(Bonferroni over the looks):

1. the leader is the survivor with the highest mean reward over its seeds;
2. every other candidate ``c`` is tested against the leader by a one-sided paired t-test on the
   per-seed differences ``leader - c`` over the seeds ``c`` has (H0: mean difference <= 0), the
   K - 1 p-values are Holm-corrected, and survivors with an adjusted p below ``alpha`` are dropped;
3. if still more than half of the round's survivors remain, only the better half by mean reward goes
   on (sequential halving), but never fewer than two: the last two race on with the rest of the budget.

Stop when one survivor is left, when the leader is separated from every other candidate (all its
adjusted p-values below ``alpha``), or when the budget allows no further round. The decision's
``separated`` is that last test for the winner. A pair whose differences are all equal has p = 0
when they are positive and 1 otherwise. The leader is picked from the same data it is tested on, as
in every racing method; ``bench/search.py`` measures the resulting error rate on simulated races.

:func:`race` needs only ``evaluate(names, seeds) -> rewards`` (len(names) x len(seeds)) and the cost
of one job in environment steps, so it races real training jobs (:func:`snn.score`, whose cache makes
a killed race resume and an extended budget reuse every finished job) and simulated ones alike.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Sequence
from dataclasses import dataclass

import numpy as np

from topokit.errors import ConstraintError
from topokit.validation import check_number

TEST = ("one-sided paired t-test of the leader vs each candidate, Holm-corrected over the candidates, "
        "alpha = (1 - confidence) / planned rounds; sequential halving as the budget schedule")


@dataclass(frozen=True)
class Round:
    """One round: the seeds every survivor has after it, the survivors it started with, the leader,
    and per candidate raced in it its mean, confidence interval and Holm-adjusted p-value (None for
    the leader)."""

    index: int
    n_seeds: int
    survivors: tuple[str, ...]
    leader: str
    means: dict
    ci: dict
    p_adjusted: dict
    eliminated: tuple[str, ...]


@dataclass(frozen=True)
class RaceResult:
    """Everything a race decided: the rounds, the rewards it saw (``rewards[name]``: one per seed in
    ``seeds[:n]``), the winner, whether it is separated from every other candidate, the confidence
    and the environment steps spent."""

    names: tuple[str, ...]
    seeds: tuple[int, ...]
    rewards: dict
    rounds: tuple[Round, ...]
    winner: str
    separated: bool
    confidence: float
    steps_per_job: int
    test: str = TEST

    def eliminated_round(self, name: str) -> int | None:
        return next((r.index for r in self.rounds if name in r.eliminated), None)

    def env_steps(self, name: str) -> int:
        return len(self.rewards[name]) * self.steps_per_job

    @property
    def env_steps_total(self) -> int:
        return sum(self.env_steps(n) for n in self.names)

    def ranking(self):
        """One row per candidate (the output contract's ``ranking.csv``): rank 1 is the winner; survivors
        by mean, then the eliminated by how late they went (later is better), then by mean."""
        import pandas as pd

        rows = []
        for name in self.names:
            r = np.asarray(self.rewards[name], float)
            low, high = mean_ci(r, self.confidence)
            rows.append({"candidate": name, "n_seeds": len(r), "env_steps": self.env_steps(name),
                         "final_mean": float(r.mean()), "ci_low": low, "ci_high": high,
                         "eliminated_round": self.eliminated_round(name)})
        frame = pd.DataFrame(rows)
        order = frame.assign(_out=frame.eliminated_round.fillna(len(self.rounds) + 1))
        order = order.sort_values(["_out", "final_mean"], ascending=[False, False], kind="stable")
        frame = frame.loc[order.index].reset_index(drop=True)
        frame.insert(1, "rank", np.arange(1, len(frame) + 1))
        frame["eliminated_round"] = frame.eliminated_round.astype("Int64")
        return frame

    def decision(self) -> dict:
        """The output contract's ``decision.json``."""
        return {"winner": self.winner, "separated": self.separated, "confidence": self.confidence,
                "test": self.test, "env_steps_total": self.env_steps_total, "rounds": len(self.rounds),
                "candidates": len(self.names)}

    def plot(self, ax=None):
        """The race: mean reward and confidence interval of every candidate after each round it ran in."""
        import matplotlib.pyplot as plt

        ax = ax or plt.subplots(figsize=(8, 4.5))[1]
        for name in self.names:
            rounds = [r for r in self.rounds if name in r.means]
            x = [r.n_seeds for r in rounds]
            mean = np.array([r.means[name] for r in rounds])
            low, high = np.array([r.ci[name] for r in rounds]).T
            line, = ax.plot(x, mean, marker="o", lw=2.5 if name == self.winner else 1,
                            label=name if name == self.winner or len(self.names) <= 12 else None)
            ax.fill_between(x, low, high, color=line.get_color(), alpha=0.12)
        ax.set(xlabel="seeds per candidate", ylabel="final evaluation reward",
               title=f"race: {self.winner} {'separated' if self.separated else 'leads (not separated)'} "
                     f"at {self.confidence:.0%}")
        ax.legend(fontsize=7)
        return ax


def mean_ci(x, confidence: float) -> tuple[float, float]:
    """Two-sided Student-t interval of the mean of ``x`` at ``confidence`` (the mean itself for n < 2)."""
    from scipy import stats

    x = np.asarray(x, float)
    if len(x) < 2 or x.std() == 0:
        return float(x.mean()), float(x.mean())
    half = stats.t.ppf(0.5 + confidence / 2, len(x) - 1) * x.std(ddof=1) / math.sqrt(len(x))
    return float(x.mean() - half), float(x.mean() + half)


def paired_p(leader, other) -> float:
    """One-sided paired t-test p-value of H0: mean(leader - other) <= 0."""
    from scipy import stats

    d = np.asarray(leader, float) - np.asarray(other, float)
    if np.allclose(d, d[0], rtol=0, atol=1e-12 * max(1.0, abs(d[0]))):
        return 0.0 if d[0] > 0 else 1.0
    return float(stats.ttest_1samp(d, 0.0, alternative="greater").pvalue)


def _compare(rewards: dict, leader: str, others) -> dict:
    """Holm-adjusted one-sided paired p-values of ``leader`` against each of ``others`` (on the seeds each has)."""
    if not others:
        return {}
    from statsmodels.stats.multitest import multipletests

    lead = rewards[leader]
    p = [paired_p(lead[:len(rewards[n])], rewards[n]) for n in others]
    return dict(zip(others, multipletests(p, method="holm")[1].tolist()))


def race(evaluate: Callable, names: Sequence[str], *, steps_per_job: int, budget: int, confidence: float = 0.95,
         min_seeds: int = 3, seeds: Sequence[int] | None = None, on_round=None) -> RaceResult:
    """Race ``names`` (see the module docstring). ``evaluate(names, seeds)`` returns their final rewards,
    shape (len(names), len(seeds)); ``budget`` is in environment steps, one job costing
    ``steps_per_job``; ``seeds`` (default 0, 1, 2, ...) is the order in which seeds are handed out;
    ``on_round(result)`` is called after every round with the race so far (e.g. to write partial results)."""
    names = tuple(names)
    if len(names) < 2:
        raise ConstraintError(f"a race needs at least two candidates, got {len(names)}; score a single one with snn.score")
    if len(set(names)) != len(names):
        dup = sorted({n for n in names if names.count(n) > 1})
        raise ConstraintError(f"candidate names must be distinct; repeated: {dup}")
    check_number("confidence", confidence, low=0, high=1, low_inclusive=False, high_inclusive=False)
    check_number("steps_per_job", steps_per_job, low=1, integer=True)
    check_number("budget", budget, low=0, integer=True)
    check_number("min_seeds", min_seeds, low=2, integer=True)
    first = len(names) * min_seeds * steps_per_job
    if budget < first:
        raise ConstraintError(f"a budget of {budget} environment steps is smaller than one round: {len(names)} "
                              f"candidates x {min_seeds} seeds x {steps_per_job} steps = {first}; raise the budget or "
                              "race fewer candidates")
    seeds = tuple(range(budget // steps_per_job)) if seeds is None else tuple(int(s) for s in seeds)
    if len(set(seeds)) != len(seeds) or len(seeds) < min_seeds:
        raise ConstraintError(f"seeds must be at least {min_seeds} distinct numbers, got {list(seeds)[:10]}")
    planned = max(1, math.ceil(math.log2(len(names))))
    alpha = (1.0 - confidence) / planned
    rewards = {n: [] for n in names}
    survivors, rounds, spent, have = names, [], 0, 0
    while len(survivors) > 1:
        left = max(1, math.ceil(math.log2(len(survivors))))  # halving rounds still needed
        affordable = (budget - spent) // (len(survivors) * steps_per_job)
        new = min_seeds if not rounds else max(1, (budget - spent) // left // (len(survivors) * steps_per_job))
        new = min(new, affordable, len(seeds) - have)
        if new < 1:
            break
        batch = seeds[have:have + new]
        values = np.asarray(evaluate(list(survivors), list(batch)), float).reshape(len(survivors), new)
        for name, row in zip(survivors, values):
            rewards[name].extend(row.tolist())
        spent += len(survivors) * new * steps_per_job
        have += new
        means = {n: float(np.mean(rewards[n])) for n in survivors}
        leader = max(survivors, key=lambda n: (means[n], -names.index(n)))
        p_all = _compare(rewards, leader, [n for n in names if n != leader])
        dropped = [n for n in survivors if n != leader and p_all[n] < alpha]
        kept = sorted((n for n in survivors if n not in dropped), key=lambda n: (-means[n], names.index(n)))
        halved = kept[max(2, math.ceil(len(survivors) / 2)):]
        rnd = Round(len(rounds) + 1, have, survivors, leader, means, {n: mean_ci(rewards[n], confidence) for n in survivors},
                    {leader: None, **{n: p_all[n] for n in survivors if n != leader}}, tuple(dropped + halved))
        rounds.append(rnd)
        survivors = tuple(n for n in survivors if n not in rnd.eliminated)
        if on_round is not None:
            on_round(_outcome(names, seeds, rewards, rounds, survivors, alpha, confidence, steps_per_job))
        if all(p < alpha for p in p_all.values()):
            break
    return _outcome(names, seeds, rewards, rounds, survivors, alpha, confidence, steps_per_job)


def _outcome(names, seeds, rewards, rounds, survivors, alpha, confidence, steps_per_job) -> RaceResult:
    """The race so far: the winner is the last survivor or the last round's leader, separated when
    its adjusted p-value against every other candidate is below ``alpha``."""
    winner = survivors[0] if len(survivors) == 1 else rounds[-1].leader
    final = _compare(rewards, winner, [n for n in names if n != winner])
    return RaceResult(names, seeds, {n: tuple(v) for n, v in rewards.items()}, tuple(rounds), winner,
                      all(p < alpha for p in final.values()), float(confidence), int(steps_per_job))


def race_scores(entries: dict, task, *, budget: int, confidence: float = 0.95, min_seeds: int = 3, seeds=None,
                protocol=None, on_round=None, **score_options):
    """Race trained networks: :func:`race` with every job a :func:`snn.score` job (cached by its
    configuration, so a killed race resumes and a larger budget reuses every finished job).
    ``entries``: ``{name: LayeredGraph or baseline name}``; ``protocol`` (default the paper's) fixes
    the training steps per job; ``score_options`` go to :func:`snn.score` (``jobs``, ``backend``,
    ``cache_dir``, ``ars``, ...). Returns the :class:`RaceResult` and ``{(name, seed): TrainResult}``."""
    from snn.score import score
    from snn.tasks import Protocol

    protocol = protocol or Protocol()
    results = {}

    def evaluate(names, batch):
        table = score({n: entries[n] for n in names}, task, seeds=batch, protocol=protocol, **score_options)
        for name, runs in zip(table.names, table.results):
            results.update({(name, s): r for s, r in zip(batch, runs)})
        return [[r.final_mean for r in runs] for runs in table.results]

    outcome = race(evaluate, list(entries), steps_per_job=protocol.steps, budget=budget, confidence=confidence,
                   min_seeds=min_seeds, seeds=seeds, on_round=on_round)
    return outcome, results
