"""rliable-style aggregate metrics (Agarwal et al. 2021) written out: checked against hand cases and
naive second implementations."""

import numpy as np
import pandas as pd
import pytest

from topokit.errors import ConstraintError

from brain_topokit.aggregate import (
    aggregate_metrics,
    bootstrap_draws,
    iqm,
    normalised_runs,
    performance_profiles,
    probability_of_improvement,
)


def test_iqm_is_the_mean_of_the_middle_half():
    assert iqm([1, 2, 3, 4, 5, 6, 7, 8]) == pytest.approx(np.mean([3, 4, 5, 6]))
    rng = np.random.default_rng(0)
    x = rng.normal(size=400)
    middle = np.sort(x)[100:300]
    assert iqm(x) == pytest.approx(middle.mean())


def test_probability_of_improvement_by_hand_and_by_counting():
    # pairs (x, y): 1>0, 1<2, 2>0, 2=2 (half), 3>0, 3>2 -> 4.5 of 6
    assert probability_of_improvement([1, 2, 3], [0, 2]) == pytest.approx(0.75)
    rng = np.random.default_rng(1)
    x, y = rng.integers(0, 5, 30), rng.integers(0, 5, 20)
    naive = sum((a > b) + 0.5 * (a == b) for a in x for b in y) / (len(x) * len(y))
    assert probability_of_improvement(x, y) == pytest.approx(naive)


def _table(shift: float, seed: int = 0, n: int = 12) -> pd.DataFrame:
    rng = np.random.default_rng(seed)
    rows = []
    for task, scale in (("A", 1.0), ("B", 1000.0)):
        for family, effect in (("brain", shift), ("degree", 0.0)):
            for t in range(n):
                level = rng.normal(effect, 1.0)
                rows += [(task, f"{family}{t}", family, s, scale * (level + rng.normal(0, 0.3))) for s in range(3)]
    return pd.DataFrame(rows, columns=["task", "topology", "family", "seed", "reward"])


def test_scores_are_normalised_per_task_over_the_table():
    runs = normalised_runs(_table(0.0))
    assert set(runs.columns) == {"task", "family", "topology", "score"} and len(runs) == 48
    assert runs.score.between(0, 1).all()


def test_a_clear_improvement_is_seen_and_none_is_not_invented():
    better = aggregate_metrics(_table(3.0), draws=300)
    poi = better["probability_of_improvement"]["brain-degree"]
    assert poi["estimate"] > 0.9 and poi["ci_low"] > 0.5
    assert better["iqm"]["brain"]["estimate"] > better["iqm"]["degree"]["estimate"]
    same = aggregate_metrics(_table(0.0, seed=3), draws=300)["probability_of_improvement"]["brain-degree"]
    assert same["ci_low"] < 0.5 < same["ci_high"]


def test_the_intervals_are_reproducible_and_contain_the_estimate():
    a, b = aggregate_metrics(_table(1.0), draws=200, seed=5), aggregate_metrics(_table(1.0), draws=200, seed=5)
    assert a == b
    for part in (a["iqm"]["brain"], a["probability_of_improvement"]["brain-degree"]):
        assert part["ci_low"] <= part["estimate"] <= part["ci_high"]


def test_the_vectorised_bootstrap_is_the_naive_one_on_the_same_resamples():
    """Each draw rebuilt by hand: the same topology indices per (task, family) stratum, then iqm and
    probability_of_improvement on the resampled arrays, the PoI averaged over tasks."""
    table = pd.concat([_table(1.0, n=7), _table(0.0, seed=2, n=5).assign(task="C")])
    runs = normalised_runs(table)
    boot = bootstrap_draws(runs, "brain", 6, np.random.default_rng(4))
    rng = np.random.default_rng(4)
    strata = {k: p.score.to_numpy() for k, p in runs.groupby(["task", "family"], sort=True)}
    picks = {k: rng.integers(0, len(x), (6, len(x))) for k, x in strata.items()}
    for d in range(6):
        sample = {k: x[picks[k][d]] for k, x in strata.items()}
        for family in ("brain", "degree"):
            assert boot[f"iqm:{family}"][d] == pytest.approx(iqm(np.concatenate([v for k, v in sample.items()
                                                                                  if k[1] == family])))
        naive = np.mean([probability_of_improvement(sample[t, "brain"], sample[t, "degree"]) for t in ("A", "B", "C")])
        assert boot["poi:brain-degree"][d] == pytest.approx(naive)


def test_performance_profiles_fall_from_one_to_zero():
    prof = performance_profiles(_table(1.0), taus=[0.0, 0.5, 1.0])
    brain = prof[prof.family == "brain"].set_index("tau").fraction
    assert brain.is_monotonic_decreasing and brain.loc[1.0] == 0.0


def test_a_missing_reference_family_is_our_error():
    with pytest.raises(ConstraintError, match="no family 'brain'"):
        aggregate_metrics(_table(0.0).replace({"family": {"brain": "uniform"}}), draws=10)
