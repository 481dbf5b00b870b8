"""Race candidates by reward: spend seeds where they decide something. The budget is allocated by
OCBA, the optimal computing budget allocation of ranking and selection (Chen, Lin, Yücesan & Chick
2000, "Simulation budget allocation for further enhancing the efficiency of ordinal optimization"),
round by round; paired sequential tests drop clear losers and say whether the winner is separated,
in the spirit of F-Race (Birattari et al. 2002).

Seeds. One seed order is shared by all candidates: a candidate with ``n`` seeds has been trained on
``seeds[:n]``, so any two candidates are compared on the seeds they share (paired).

Rounds. Round 1 gives every candidate ``min_seeds`` seeds. Every later round spends
``left / rounds_left`` jobs (``left``: the budget not yet spent, in jobs; ``rounds_left`` of the
``R`` planned rounds, default ``R = 2 ceil(log2 K)``) on the survivors by OCBA: with ``b`` the
leader and ``Δ_i = mean_b - mean_i``, the target seed counts after the round are

    N_i ∝ (σ / Δ_i)^2 (i ≠ b),    N_b = σ sqrt(Σ_{i≠b} N_i^2 / σ^2),

(σ: the pooled within-candidate standard deviation, common to all, so it cancels), which
asymptotically maximises the probability of picking the true best for a fixed budget: the leader
and its closest rivals get the seeds, clear losers get none. The round's jobs go to the candidates
furthest below their targets (largest remainder).

After each round, with ``alpha = (1 - confidence) / R`` (Bonferroni over the planned looks):

1. the leader is the survivor with the highest mean reward over its seeds;
2. every other candidate ``c`` is tested against the leader by a one-sided paired t-test on the
   per-seed differences ``leader - c`` over the seeds both have (H0: mean difference <= 0), the
   K - 1 p-values are Holm-corrected, and survivors with an adjusted p below ``alpha`` are dropped.

Stop when one survivor is left, when the leader is separated from every other candidate (all its
adjusted p-values below ``alpha``), or when the budget or the planned rounds are spent. The
decision's ``separated`` is that last test for the winner. A pair whose differences are all equal
has p = 0 when they are positive and 1 otherwise. The leader is picked from the same data it is
tested on, as in every racing method; ``bench/search.py`` measures by simulation both the error
rate and how often a "separated" winner is the true best.

:func:`race` needs only ``evaluate({name: seeds}) -> {name: rewards}`` and the cost of one job in
environment steps, so it races real training jobs (:func:`race_scores`, whose :func:`snn.score`
cache makes a killed race resume and an extended budget reuse every finished job) and simulated
ones alike.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from numbers import Integral, Real

import numpy as np

from topokit.errors import ConstraintError
from topokit.validation import InstanceOf, Interval, validate_params

TEST = ("one-sided paired t-test of the leader vs each candidate on their shared seeds, Holm-corrected over the "
        "candidates, alpha = (1 - confidence) / planned rounds; OCBA allocation of the seeds")


@dataclass(frozen=True)
class Round:
    """One round: the survivors it started with, the leader after it, and per survivor its seeds so
    far, mean, confidence interval and Holm-adjusted p-value (None for the leader)."""

    index: int
    n_seeds: dict
    survivors: tuple[str, ...]
    leader: str
    means: dict
    ci: dict
    p_adjusted: dict
    eliminated: tuple[str, ...]


@dataclass(frozen=True)
class RaceResult:
    """Everything a race decided (frozen; made by :func:`race`).

    Parameters
    ----------
    names : tuple of str
        The candidates, in the order given.
    seeds : tuple of int
        The shared seed order; candidate ``c`` was trained on ``seeds[:len(rewards[c])]``.
    rewards : dict
        ``{name: tuple of final rewards}``, one per seed it got.
    rounds : tuple of Round
        What each round saw and decided.
    winner : str
        The last survivor, or the last round's leader.
    separated : bool
        Whether the winner is significantly better than every other candidate (its Holm-adjusted
        one-sided paired p-values all below ``(1 - confidence) / planned rounds``).
    confidence : float
        The confidence the race was run at.
    steps_per_job : int
        Environment steps of one job.
    test : str
        The test and allocation, in words (``decision.json``'s ``test``).

    Examples
    --------
    >>> result = race(lambda plan: {n: [{"a": 2.0, "b": 1.0}[n] + s % 3 for s in seeds] for n, seeds in plan.items()},
    ...               ["a", "b"], steps_per_job=10, budget=100)
    >>> result.winner, result.separated, result.env_steps("a"), result.eliminated_round("b")
    ('a', True, 20, 1)
    >>> result.ranking()[["candidate", "rank", "n_seeds"]].values.tolist()
    [['a', 1, 2], ['b', 2, 2]]
    """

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
        """The round that dropped a candidate.

        Parameters
        ----------
        name : str
            A candidate.

        Returns
        -------
        int or None
            The round's index (1-based), or None for a survivor.
        """
        return next((r.index for r in self.rounds if name in r.eliminated), None)

    def env_steps(self, name: str) -> int:
        """The environment steps spent on one candidate.

        Parameters
        ----------
        name : str
            A candidate.

        Returns
        -------
        int
            Its seeds times ``steps_per_job``.
        """
        return len(self.rewards[name]) * self.steps_per_job

    @property
    def env_steps_total(self) -> int:
        """The environment steps the race spent on all candidates."""
        return sum(self.env_steps(n) for n in self.names)

    def ranking(self):
        """One row per candidate: the output contract's ``ranking.csv``.

        Returns
        -------
        pandas.DataFrame
            Columns ``candidate, rank, n_seeds, env_steps, final_mean, ci_low, ci_high,
            eliminated_round``; rank 1 is the winner, then the survivors by mean, then the
            eliminated by how late they went (later is better), then by mean.
        """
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
        """The output contract's ``decision.json``.

        Returns
        -------
        dict
            ``winner``, ``separated``, ``confidence``, ``test``, ``env_steps_total``, ``rounds`` and
            ``candidates``.
        """
        return {"winner": self.winner, "separated": self.separated, "confidence": self.confidence,
                "test": self.test, "env_steps_total": self.env_steps_total, "rounds": len(self.rounds),
                "candidates": len(self.names)}

    def plot(self, ax=None):
        """Draw the race: mean reward and interval of every candidate after each round it ran in.

        Parameters
        ----------
        ax : matplotlib.axes.Axes, optional
            Where to draw (default: a new 8 x 4.5 in figure).

        Returns
        -------
        matplotlib.axes.Axes
            Seeds per candidate on x, mean final reward on y, the winner in a thick line.
        """
        import matplotlib.pyplot as plt

        ax = ax or plt.subplots(figsize=(8, 4.5))[1]
        for name in self.names:
            rounds = [r for r in self.rounds if name in r.means]
            x = [r.n_seeds[name] for r in rounds]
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
    """Two-sided Student-t interval of the mean: ``mean ± t_{(1+c)/2, n-1} s / sqrt(n)``.

    Parameters
    ----------
    x : array_like
        The rewards of one candidate, one per seed.
    confidence : float
        In (0, 1).

    Returns
    -------
    tuple of float
        ``(low, high)``; the mean twice when ``x`` has fewer than two values or no spread.

    Examples
    --------
    >>> low, high = mean_ci([1.0, 2.0, 3.0], 0.95)
    >>> round(low, 3), round(high, 3)
    (-0.484, 4.484)
    """
    from scipy import stats

    x = np.asarray(x, float)
    if len(x) < 2 or x.std() == 0:
        return float(x.mean()), float(x.mean())
    half = stats.t.ppf(0.5 + confidence / 2, len(x) - 1) * x.std(ddof=1) / math.sqrt(len(x))
    return float(x.mean() - half), float(x.mean() + half)


def paired_p(leader, other) -> float:
    """One-sided paired t-test p-value of H0: mean(leader - other) <= 0 (:func:`scipy.stats.ttest_rel`).

    Parameters
    ----------
    leader, other : array_like
        Rewards of two candidates on the same seeds, in the same order.

    Returns
    -------
    float
        The p-value; 0 when every difference is the same positive number, 1 when they are all the
        same and not positive (the t statistic is undefined there).

    Examples
    --------
    >>> paired_p([3.0, 5.0, 4.0], [2.0, 4.5, 3.0]) < 0.05
    True
    >>> paired_p([1.0, 1.0], [1.0, 1.0])
    1.0
    """
    from scipy import stats

    d = np.asarray(leader, float) - np.asarray(other, float)
    if np.allclose(d, d[0], rtol=0, atol=1e-12 * max(1.0, abs(d[0]))):
        return 0.0 if d[0] > 0 else 1.0
    return float(stats.ttest_rel(leader, other, alternative="greater").pvalue)


def _compare(rewards: dict, leader: str, others) -> dict:
    """Holm-adjusted one-sided paired p-values of ``leader`` against each of ``others``, each pair on
    the seeds both have (a prefix of the shared seed order)."""
    if not others:
        return {}
    from statsmodels.stats.multitest import multipletests

    lead = rewards[leader]
    shared = [min(len(lead), len(rewards[n])) for n in others]
    p = [paired_p(lead[:k], rewards[n][:k]) for n, k in zip(others, shared)]
    return dict(zip(others, multipletests(p, method="holm")[1].tolist()))


def ocba_targets(means: dict, total: int) -> dict:
    """OCBA seed counts (Chen et al. 2000) of the candidates in ``means`` for ``total`` jobs in all.

    With ``b`` the best mean and ``Δ_i = mean_b - mean_i`` (floored at 1e-6 of the spread of the
    means, or at 1e-6 when they are all equal, so ties ask for many seeds rather than divide by zero), ``N_i ∝ 1 / Δ_i^2`` for
    ``i ≠ b`` and ``N_b = sqrt(Σ_{i≠b} N_i^2)`` (a common noise level, which cancels).

    Parameters
    ----------
    means : dict
        ``{name: mean reward}`` of the candidates still raced.
    total : int
        The number of jobs the targets add up to.

    Returns
    -------
    dict
        ``{name: target seed count}`` (floats summing to ``total``).

    Examples
    --------
    >>> t = ocba_targets({"a": 10.0, "b": 9.0, "c": 0.0}, 100)
    >>> t["a"] > t["b"] > t["c"], round(sum(t.values()))
    (True, 100)
    """
    best = max(means, key=means.get)
    spread = float(np.ptp(list(means.values())))
    floor = 1e-6 * (spread if spread > 0 else 1.0)
    weight = {n: 1.0 / max(means[best] - m, floor) ** 2 for n, m in means.items() if n != best}
    weight[best] = math.sqrt(sum(w * w for w in weight.values())) if weight else 1.0
    scale = total / sum(weight.values())
    return {n: weight[n] * scale for n in means}


def _allocate(means: dict, have: dict, jobs: int, cap: int) -> dict:
    """``jobs`` new seeds for the candidates of ``means``: each gets its shortfall below its OCBA target
    (:func:`ocba_targets` of all their seeds plus ``jobs``) in proportion, rounded by largest
    remainder, none beyond ``cap`` seeds in all."""
    targets = ocba_targets(means, sum(have[n] for n in means) + jobs)
    short = {n: min(max(0.0, targets[n] - have[n]), cap - have[n]) for n in means}
    total = sum(short.values())
    if total <= 0:
        return {}
    share = {n: v * min(jobs, total) / total for n, v in short.items()}
    new = {n: int(v) for n, v in share.items()}
    by_remainder = sorted(share, key=lambda n: new[n] - share[n])  # largest fractional part first (stable)
    for n in by_remainder[:round(sum(share.values())) - sum(new.values())]:
        new[n] += 1
    return {n: k for n, k in new.items() if k > 0}


#: What :func:`race` and :func:`race_scores` declare of the race's own arguments.
RACE_PARAMETERS = dict(confidence=Interval(Real, 0, 1, closed="neither"), budget=Interval(Integral, 0),
                       min_seeds=Interval(Integral, 2), rounds=Interval(Integral, 1, none_ok=True))


@validate_params(steps_per_job=Interval(Integral, 1), **RACE_PARAMETERS)
def race(evaluate: Callable, names: Sequence[str], *, steps_per_job: int, budget: int, confidence: float = 0.95,
         min_seeds: int = 2, rounds: int | None = None, seeds: Sequence[int] | None = None,
         on_round=None) -> RaceResult:
    """Race ``names`` by reward, spending at most ``budget`` environment steps (see the module docstring).

    Parameters
    ----------
    evaluate : callable
        ``evaluate({name: [seed, ...]}) -> {name: [reward, ...]}``: the final reward of each asked
        job, in the order of its seeds; a job is asked for once.
    names : sequence of str
        Distinct candidate names (at least two).
    steps_per_job : int
        Environment steps of one job (one candidate trained on one seed).
    budget : int
        Total environment steps; at least one round (``len(names) * min_seeds * steps_per_job``).
    confidence : float
        In (0, 1): the confidence of the tests, ``alpha = (1 - confidence) / rounds``.
    min_seeds : int
        Seeds of every candidate in round 1 (at least 2, the fewest a paired t-test takes).
    rounds : int, optional
        Planned rounds ``R``, the looks ``alpha`` is split over (default ``2 ceil(log2 K)``).
    seeds : sequence of int, optional
        The shared seed order (default ``0, 1, 2, ...``).
    on_round : callable, optional
        ``on_round(result)``, called after every round with the race so far (e.g. to write partial
        results).

    Returns
    -------
    RaceResult
        The rounds, every reward seen, the winner and whether it is separated.

    Examples
    --------
    >>> rng = np.random.default_rng(0)
    >>> means = {"a": 10.0, "b": 5.0, "c": 0.0}
    >>> evaluate = lambda plan: {n: [means[n] + rng.normal() for _ in s] for n, s in plan.items()}
    >>> result = race(evaluate, list(means), steps_per_job=100, budget=3000)
    >>> result.winner, result.separated, result.env_steps_total <= 3000
    ('a', True, True)
    """
    names = tuple(names)
    if len(names) < 2:
        raise ConstraintError(f"a race needs at least two candidates, got {len(names)}; score a single one with snn.score")
    if len(set(names)) != len(names):
        dup = sorted({n for n in names if names.count(n) > 1})
        raise ConstraintError(f"candidate names must be distinct; repeated: {dup}")
    planned = max(2, 2 * math.ceil(math.log2(len(names)))) if rounds is None else rounds
    first = len(names) * min_seeds * steps_per_job
    if budget < first:
        raise ConstraintError(f"a budget of {budget} environment steps is smaller than one round: {len(names)} "
                              f"candidates x {min_seeds} seeds x {steps_per_job} steps = {first}; raise the budget or "
                              "race fewer candidates")
    seeds = tuple(range(budget // steps_per_job)) if seeds is None else tuple(int(s) for s in seeds)
    if len(set(seeds)) != len(seeds) or len(seeds) < min_seeds:
        raise ConstraintError(f"seeds must be at least {min_seeds} distinct numbers, got {list(seeds)[:10]}")
    alpha = (1.0 - confidence) / planned
    rewards = {n: [] for n in names}
    survivors, done, left = names, [], budget // steps_per_job
    while len(survivors) > 1 and len(done) < planned and left > 0:
        means = {n: float(np.mean(rewards[n])) for n in survivors} if done else {}
        new = (dict.fromkeys(names, min_seeds) if not done else
               _allocate(means, {n: len(rewards[n]) for n in survivors}, max(1, left // (planned - len(done))), len(seeds)))
        if not new:
            break
        got = evaluate({n: list(seeds[len(rewards[n]):len(rewards[n]) + k]) for n, k in new.items()})
        for n, k in new.items():
            values = np.asarray(got[n], float).reshape(k)
            rewards[n].extend(values.tolist())
        left -= sum(new.values())
        means = {n: float(np.mean(rewards[n])) for n in survivors}
        leader = max(survivors, key=lambda n: (means[n], -names.index(n)))
        p_all = _compare(rewards, leader, [n for n in names if n != leader])
        dropped = tuple(n for n in survivors if n != leader and p_all[n] < alpha)
        done.append(Round(len(done) + 1, {n: len(rewards[n]) for n in survivors}, survivors, leader, means,
                          {n: mean_ci(rewards[n], confidence) for n in survivors},
                          {leader: None, **{n: p_all[n] for n in survivors if n != leader}}, dropped))
        survivors = tuple(n for n in survivors if n not in dropped)
        if on_round is not None:
            on_round(_outcome(names, seeds, rewards, done, survivors, alpha, confidence, steps_per_job))
        if all(p < alpha for p in p_all.values()):
            break
    return _outcome(names, seeds, rewards, done, survivors, alpha, confidence, steps_per_job)


def _outcome(names, seeds, rewards, rounds, survivors, alpha, confidence, steps_per_job) -> RaceResult:
    """The race so far: the winner is the last survivor or the last round's leader, separated when
    its adjusted p-value against every other candidate is below ``alpha``."""
    winner = survivors[0] if len(survivors) == 1 else rounds[-1].leader
    final = _compare(rewards, winner, [n for n in names if n != winner])
    return RaceResult(names, seeds, {n: tuple(v) for n, v in rewards.items()}, tuple(rounds), winner,
                      all(p < alpha for p in final.values()), float(confidence), int(steps_per_job))


@validate_params(protocol=InstanceOf("snn.tasks:Protocol", "a Protocol", none_ok=True), **RACE_PARAMETERS)
def race_scores(entries: dict, task, *, budget: int, confidence: float = 0.95, min_seeds: int = 2,
                rounds: int | None = None, seeds=None, protocol=None, on_round=None, ars=None, snn_options=None,
                baseline_params=None, **run_options):
    """Race trained networks: :func:`race` with every job a :func:`snn.score` job.

    Every entry's policy is built once (:func:`snn.scoring.prepare`), and each round's jobs go through
    :func:`snn.scoring.run_planned`, cached by their configuration: a killed race resumes and a larger
    budget reuses every finished job.

    Parameters
    ----------
    entries : dict
        ``{name: LayeredGraph or baseline name}``.
    task : str or Task
        The gymnasium task.
    budget, confidence, min_seeds, rounds, seeds, on_round
        As in :func:`race`; ``budget`` in environment steps.
    protocol : Protocol, optional
        Training protocol of every job (default the paper's); ``protocol.steps`` is a job's cost.
    ars, snn_options, baseline_params
        As in :func:`snn.score`.
    **run_options
        ``jobs``, ``workers``, ``backend``, ``cache_dir``, ``progress``, ``optimizer`` of :func:`snn.score`.

    Returns
    -------
    RaceResult
        The race (see :func:`race`).
    dict
        ``{(name, seed): TrainResult}`` of every job the race used.

    Examples
    --------
    >>> import tempfile
    >>> from snn.tasks import ARSConfig, Protocol
    >>> with tempfile.TemporaryDirectory() as cache:
    ...     result, runs = race_scores({"linear": "linear", "mlp": "mlp"}, "MountainCarContinuous-v0", budget=8_000,
    ...                                protocol=Protocol(steps=2_000, eval_every=2_000, eval_episodes=1),
    ...                                ars=ARSConfig(2, 1, 0.02, 0.3), cache_dir=cache, progress=False,
    ...                                baseline_params=20)
    >>> result.winner in ("linear", "mlp"), len(runs) == sum(map(len, result.rewards.values()))
    (True, True)
    """
    from snn.scoring import prepare, run_planned
    from snn.tasks import Protocol

    protocol = protocol or Protocol()
    prepared = prepare(entries, task, ars=ars, snn_options=snn_options, baseline_params=baseline_params)
    results = {}

    def evaluate(plan):
        results.update(run_planned(prepared, task, plan, protocol=protocol, snn_options=snn_options, **run_options))
        return {name: [results[name, s].final_mean for s in batch] for name, batch in plan.items()}

    outcome = race(evaluate, list(entries), steps_per_job=protocol.steps, budget=budget, confidence=confidence,
                   min_seeds=min_seeds, rounds=rounds, seeds=seeds, on_round=on_round)
    return outcome, results
