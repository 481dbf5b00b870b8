"""Brain minus null, paired by brain topology: hand-computed differences, an exact Wilcoxon p checked by
enumerating every sign assignment, seeds paired, and no dependence on row order."""

from itertools import product

import numpy as np
import pandas as pd
import pytest

from brain_topokit.paired import null_name, pair_differences, paired_contrasts

TASK = "MountainCarContinuous-v0"


def table(differences, seeds=(0, 1), uniform_for=()):
    """Brain topology B<i> scores 10 + i + d_i on every seed, its degree null 10 + i; uniform nulls only
    for ``uniform_for``."""
    rows = []
    for i, d in enumerate(differences):
        brain = f"B{i}"
        for s in seeds:
            rows += [(TASK, brain, "brain", s, 10.0 + i + d + s), (TASK, null_name(brain, "degree"), "degree", s, 10.0 + i + s)]
            if i in uniform_for:
                rows.append((TASK, null_name(brain, "uniform"), "uniform", s, 0.0))
    return pd.DataFrame(rows, columns=["task", "topology", "family", "seed", "reward"])


def exact_wilcoxon_p(d):
    """Two-sided signed-rank p by enumerating the 2^n sign assignments (distinct |d|, no zeros)."""
    ranks = np.argsort(np.argsort(np.abs(d))) + 1
    observed = ranks[d > 0].sum()
    stats = np.array([ranks[np.array(signs, bool)].sum() for signs in product((0, 1), repeat=len(d))])
    mean = ranks.sum() / 2
    return float(np.mean(np.abs(stats - mean) >= abs(observed - mean) - 1e-9))


def test_hand_computed_pairs():
    out = paired_contrasts(table([1.0, 2.0, 3.0, 4.0, 5.0], uniform_for=(0,)))[TASK]
    assert set(out) == {"brain-degree"}                 # one uniform pair only: no contrast from it
    c = out["brain-degree"]
    assert c["pairs"] == 5 and c["wins"] == 5
    assert c["mean"] == pytest.approx(3.0) and c["median"] == pytest.approx(3.0)
    assert c["p_wilcoxon"] == pytest.approx(2 / 32)     # all five positive: 2 of the 32 sign assignments
    assert c["ci_low"] <= 3.0 <= c["ci_high"] and 1.0 <= c["ci_low"] and c["ci_high"] <= 5.0


def test_wilcoxon_p_matches_the_enumerated_distribution():
    d = np.array([3.1, -0.4, 2.2, 1.7, -2.9, 4.4, 0.8, -1.3])
    c = paired_contrasts(table(d))[TASK]["brain-degree"]
    assert c["p_wilcoxon"] == pytest.approx(exact_wilcoxon_p(d))
    assert c["wins"] == 5 and c["mean"] == pytest.approx(d.mean())


def test_only_the_seeds_both_have_are_paired():
    frame = table([2.0, -1.0])
    frame = frame[~((frame.topology == "B0 degree") & (frame.seed == 1))]     # the null lost seed 1
    frame.loc[(frame.topology == "B0") & (frame.seed == 1), "reward"] = 1000.0  # so seed 1 of B0 must not count
    assert pair_differences(frame, TASK, "degree") == {"B0": pytest.approx(2.0), "B1": pytest.approx(-1.0)}


def test_constant_differences_have_a_point_interval_and_the_answer_ignores_row_order():
    frame = table([1.5, 1.5, 1.5])
    c = paired_contrasts(frame)[TASK]["brain-degree"]
    assert c["ci_low"] == c["ci_high"] == pytest.approx(1.5)
    noisy = table([0.3, -1.2, 2.5, 0.9, -0.1, 1.8])
    shuffled = noisy.sample(frac=1, random_state=3).reset_index(drop=True)
    assert paired_contrasts(shuffled) == paired_contrasts(noisy)
    assert paired_contrasts(table([0.0, 0.0]))[TASK]["brain-degree"]["p_wilcoxon"] == 1.0
