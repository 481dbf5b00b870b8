"""Aggregate metrics across tasks, after Agarwal et al. 2021 (rliable; "Deep reinforcement learning at
the edge of the statistical precipice", NeurIPS): the interquartile mean (IQM) of normalised scores
with stratified-bootstrap confidence intervals, the probability of improvement of one family over
another, and performance profiles.

A *run* here is one topology on one task: its score is the mean reward over its seeds, normalised per
task by the table's own range, ``(r - min) / (max - min)`` over every job of that task (so 0 is the
table's worst job and 1 its best on each task; say so when reporting). The bootstrap resamples
topologies within each task (stratified by task), since the question is how topologies generalise.
Written out rather than imported: rliable 1.2 needs arch < 8, which does not import with current pandas.
"""

from __future__ import annotations

import numpy as np

from brain_topokit.variance import check_table


def normalised_runs(frame):
    """One row per (task, family, topology): the mean reward over seeds, min-max normalised per task
    over every job of that task (``score`` column)."""
    frame = check_table(frame)
    low = frame.groupby("task")["reward"].transform("min")
    span = (frame.groupby("task")["reward"].transform("max") - low).replace(0.0, 1.0)
    scored = frame.assign(score=(frame["reward"] - low) / span)
    return scored.groupby(["task", "family", "topology"], as_index=False)["score"].mean()


def iqm(scores) -> float:
    """The interquartile mean: the mean of the middle 50% of ``scores`` (scipy's 25% trimmed mean)."""
    from scipy.stats import trim_mean

    return float(trim_mean(np.asarray(scores, dtype=np.float64), 0.25))


def probability_of_improvement(x, y) -> float:
    """``P(X > Y) + P(X = Y) / 2`` for one score drawn from ``x`` and one from ``y`` (the Mann-Whitney
    U statistic over ``len(x) * len(y)``)."""
    x, y = np.asarray(x, dtype=np.float64), np.asarray(y, dtype=np.float64)
    greater = (x[:, None] > y[None, :]).sum() + 0.5 * (x[:, None] == y[None, :]).sum()
    return float(greater / (len(x) * len(y)))


def bootstrap_draws(runs, reference: str, draws: int, rng) -> dict:
    """``{"iqm:<family>" | "poi:<reference>-<family>": (draws,) array}``: the statistics of
    :func:`aggregate_metrics` over ``draws`` stratified resamples of ``runs`` (topologies drawn with
    replacement within each (task, family), all draws at once). A resample's probability of
    improvement is ``c_x' C c_y / (n_x n_y)``, with ``C`` the pairwise (>, = counted half) matrix of
    the stratum's scores and ``c`` the counts each score was drawn (one matrix product per task)."""
    from scipy.stats import trim_mean

    strata = {key: part["score"].to_numpy(np.float64) for key, part in runs.groupby(["task", "family"], sort=True)}
    picks = {key: rng.integers(0, len(x), (draws, len(x))) for key, x in strata.items()}
    tasks, families = sorted({t for t, _ in strata}), sorted({f for _, f in strata})
    out = {f"iqm:{f}": trim_mean(np.concatenate([strata[key][picks[key]] for key in strata if key[1] == f], axis=1),
                                 0.25, axis=1) for f in families}

    def counts(key):
        c = np.zeros((draws, len(strata[key])))
        np.add.at(c, (np.arange(draws)[:, None], picks[key]), 1.0)
        return c

    for other in (f for f in families if f != reference):
        per_task = []
        for task in (t for t in tasks if (t, reference) in strata and (t, other) in strata):
            x, y = strata[task, reference], strata[task, other]
            pairs = (x[:, None] > y[None, :]) + 0.5 * (x[:, None] == y[None, :])
            per_task.append(np.einsum("dx,xy,dy->d", counts((task, reference)), pairs, counts((task, other)))
                            / (len(x) * len(y)))
        out[f"poi:{reference}-{other}"] = np.mean(per_task, axis=0) if per_task else np.full(draws, np.nan)
    return out


def aggregate_metrics(frame, *, reference: str = "brain", draws: int = 2000, seed: int = 0,
                      confidence: float = 0.95) -> dict:
    """IQM per family and the probability of improvement of ``reference`` over every other family,
    each with a stratified-bootstrap percentile interval (``draws`` resamples, seeded).

    Parameters
    ----------
    frame : pandas.DataFrame
        A rewards table with the columns ``task, topology, family, seed, reward``.
    reference : str, default "brain"
        The family compared with each other one.
    draws : int, default 2000
        Bootstrap resamples.
    seed : int, default 0
        Seed of the resampling.
    confidence : float, default 0.95
        Coverage of the intervals.

    Returns
    -------
    dict
        ``{"iqm": {family: {estimate, ci_low, ci_high}}, "probability_of_improvement":
        {"<reference>-<family>": {estimate, ci_low, ci_high}}, "normalisation": str, "draws": int}``;
        the probability of improvement is averaged over the tasks both families were run on.
    """
    from topokit.errors import ConstraintError

    runs = normalised_runs(frame)
    families = sorted(runs["family"].unique())
    if reference not in families:
        raise ConstraintError(f"the rewards table has no family {reference!r} to compare (families: {', '.join(families)})")
    rng = np.random.default_rng(seed)

    def point(sample) -> dict:
        out = {f"iqm:{f}": iqm(sample.loc[sample.family == f, "score"]) for f in families}
        for other in (f for f in families if f != reference):
            per_task = [probability_of_improvement(part.loc[part.family == reference, "score"],
                                                   part.loc[part.family == other, "score"])
                        for _, part in sample.groupby("task") if {reference, other} <= set(part.family)]
            out[f"poi:{reference}-{other}"] = float(np.mean(per_task)) if per_task else float("nan")
        return out

    estimate = point(runs)
    boot = bootstrap_draws(runs, reference, draws, rng)
    tail = 100 * (1 - confidence) / 2

    def summary(key: str) -> dict:
        low, high = np.nanpercentile(boot[key], [tail, 100 - tail])
        return {"estimate": estimate[key], "ci_low": float(low), "ci_high": float(high)}

    return {"iqm": {f: summary(f"iqm:{f}") for f in families},
            "probability_of_improvement": {k[4:]: summary(k) for k in estimate if k.startswith("poi:")},
            "normalisation": "min-max per task over every job of the table; a run = a topology's mean over seeds",
            "draws": int(draws)}


def performance_profiles(frame, taus=None):
    """The fraction of runs of each family whose normalised score exceeds each threshold ``tau``
    (Agarwal et al. 2021's performance profile); a DataFrame with columns ``family, tau, fraction``."""
    import pandas as pd

    runs = normalised_runs(frame)
    taus = np.linspace(0.0, 1.0, 51) if taus is None else np.asarray(taus, dtype=np.float64)
    rows = [(family, float(t), float((part["score"].to_numpy() > t).mean()))
            for family, part in runs.groupby("family") for t in taus]
    return pd.DataFrame(rows, columns=["family", "tau", "fraction"])
