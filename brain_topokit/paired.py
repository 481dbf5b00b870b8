"""Brain-derived minus null topologies, paired by the brain topology each null was drawn from (issue 32).

The mixed model of :mod:`brain_topokit.variance` assumes normal topology effects and seed noise; a few
tasks' rewards are far from that (MountainCar: most seeds reach the flag, a few never do). This is the
check that assumes neither. In the three-family design (:mod:`brain_topokit.families`) every null is
drawn from one brain topology ``b`` and named :func:`null_name` ``(b, family)``,
and all are trained on the same seeds. Per task and null family, with ``S`` the seeds both have:

    d_b = mean_{s in S} reward(b, s) - mean_{s in S} reward(null of b, s)

over the brain topologies whose null was trained. Reported: the number of pairs, the mean of ``d_b``
with a 95% BCa bootstrap interval over pairs (:func:`scipy.stats.bootstrap`), the median, how many
pairs the brain topology wins, and the two-sided Wilcoxon signed-rank p of ``d_b``
(:func:`scipy.stats.wilcoxon`; its exact distribution when there are fewer than 50 pairs and no ties).
"""

from __future__ import annotations

import numpy as np

from brain_topokit.variance import CONFIDENCE, REFERENCE, check_table


def null_name(brain: str, family: str) -> str:
    """The name of the ``family`` null drawn from brain topology ``brain``: ``"<brain> <family>"``
    (:func:`brain_topokit.families.family_topologies` names its nulls so)."""
    return f"{brain} {family}"


def pair_differences(frame, task: str, family: str) -> dict:
    """``{brain topology: d_b}`` on ``task`` for the nulls of ``family`` (see the module docstring)."""
    part = frame[frame.task == task]
    table = part.pivot_table(index="topology", columns="seed", values="reward", aggfunc="mean")
    out = {}
    for brain in sorted(set(part.topology[part.family == REFERENCE])):
        null = null_name(brain, family)
        if null not in table.index:
            continue
        both = table.loc[brain].notna() & table.loc[null].notna()
        if both.any():
            out[brain] = float(table.loc[brain][both].mean() - table.loc[null][both].mean())
    return out


def paired_contrasts(frame, *, draws: int = 10_000, seed: int = 0) -> dict:
    """Per task, ``{"brain-<family>": {pairs, mean, ci_low, ci_high, median, wins, p_wilcoxon}}`` for each
    null family with at least 2 pairs (a rewards table with the columns of ``rewards.csv``; names as
    :func:`~brain_topokit.families.family_topologies` makes them). ``draws`` bootstrap resamples, seeded by
    ``seed``. A pair set whose differences are all equal has no spread: its interval is that value."""
    from scipy import stats

    frame = check_table(frame)
    out = {}
    for task in sorted(frame.task.unique(), key=str):
        rows = {}
        for family in sorted(set(frame.family[frame.task == task]) - {REFERENCE}):
            d = np.array(list(pair_differences(frame, task, family).values()))
            if len(d) < 2:
                continue
            if np.ptp(d) == 0:
                low = high = float(d[0])
            else:
                ci = stats.bootstrap((d,), np.mean, n_resamples=draws, confidence_level=CONFIDENCE, method="BCa",
                                     random_state=np.random.default_rng(seed)).confidence_interval
                low, high = float(ci.low), float(ci.high)
            p = float(stats.wilcoxon(d).pvalue) if np.any(d != 0) else 1.0
            rows[f"{REFERENCE}-{family}"] = {"pairs": int(len(d)), "mean": float(d.mean()), "ci_low": low,
                                             "ci_high": high, "median": float(np.median(d)),
                                             "wins": int((d > 0).sum()), "p_wilcoxon": p}
        if rows:
            out[task] = rows
    return out
