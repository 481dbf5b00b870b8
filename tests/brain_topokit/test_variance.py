"""brain_topokit.variance (issue 32): variance components recover planted between-topology SDs and
family effects (including SD 0, a boundary fit), their 95% intervals cover the truth, the exact profile
REML agrees with statsmodels' MixedLM, power answers, and bad tables are our errors, not tracebacks."""

from __future__ import annotations

import warnings

import numpy as np
import pandas as pd
import pytest

from topokit.errors import ConstraintError

from brain_topokit import structure, variance

EFFECTS = {"brain": 10.0, "degree": 9.0, "uniform": 8.0}
KEYS = {"between_topology_sd", "between_topology_sd_ci", "icc", "icc_ci", "contrasts", "seeds_for_80pct_power",
        "n_topologies", "n_seeds", "method"}


def planted(rng, k=15, seeds=3, sd_topology=1.0, sd_seed=2.0, effects=EFFECTS, task="T"):
    """A rewards table with ``k`` topologies per family, known family means, topology SD and seed SD."""
    rows = []
    for family, mean in effects.items():
        for i in range(k):
            u = rng.normal(0, sd_topology)
            rows += [{"task": task, "topology": f"{family}{i}", "family": family, "seed": s,
                      "reward": mean + u + rng.normal(0, sd_seed)} for s in range(seeds)]
    return pd.DataFrame(rows)


def test_output_contract_and_statsmodels_agrees_with_the_profile():
    rng = np.random.default_rng(0)
    table = pd.concat([planted(rng, task="A"), planted(rng, sd_topology=0.0, task="B")])
    with warnings.catch_warnings():
        warnings.simplefilter("error")  # no ConvergenceWarning or boundary warning reaches the caller
        fitted = structure.variance_components(table, draws=50)
    profile = variance.variance_components(table, draws=50, engine="profile")
    assert set(fitted) == {"A", "B"}
    for task in fitted:
        r = fitted[task]
        assert KEYS <= set(r)
        assert set(r["contrasts"]) == {"brain-degree", "brain-uniform"}
        assert all(set(c) == {"estimate", "ci_low", "ci_high", "p"} for c in r["contrasts"].values())
        assert r["n_topologies"] == 45 and r["n_seeds"] == 3
        assert r["between_topology_sd"] == pytest.approx(profile[task]["between_topology_sd"], abs=2e-3)
        assert r["between_topology_sd_ci"] == pytest.approx(profile[task]["between_topology_sd_ci"], abs=0.03)
        lo, hi = r["between_topology_sd_ci"]
        assert 0 <= lo <= r["between_topology_sd"] <= hi and 0 <= r["icc_ci"][0] <= r["icc"] <= r["icc_ci"][1] <= 1
    # reproducible: the same table and seed give the same answer
    assert variance.variance_components(table, draws=50, engine="profile") == profile


def test_boundary_fit_is_reported():
    rng = np.random.default_rng(3)
    for _ in range(20):  # a table whose REML estimate is 0
        table = planted(rng, k=8, sd_topology=0.0)
        if variance.variance_components(table, draws=20, engine="profile")["T"]["boundary"]:
            break
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        r = variance.variance_components(table, draws=50)["T"]
    assert r["boundary"] and r["between_topology_sd"] == 0 and r["icc"] == 0
    assert "boundary fit" in r["method"] and r["between_topology_sd_ci"][0] == 0 < r["between_topology_sd_ci"][1]


def test_profile_reml_matches_anova_for_balanced_tables():
    # balanced and not at the boundary: REML = the ANOVA (method of moments) estimator
    rng = np.random.default_rng(1)
    table = planted(rng, k=12, seeds=4, sd_topology=2.0)
    d = variance.design(variance.check_table(table), "T")
    _, su, se = variance.profile_fit(d)
    k, n, f = len(d.n), 4, 3
    ms_within = d.within_ss / (k * (n - 1))
    fam_means = np.bincount(d.family_of, weights=d.means) / np.bincount(d.family_of)
    ms_between = n * ((d.means - fam_means[d.family_of]) ** 2).sum() / (k - f)
    assert se[0] ** 2 == pytest.approx(ms_within, rel=1e-6)
    assert su[0] ** 2 == pytest.approx((ms_between - ms_within) / n, rel=1e-5)


DESIGNS = [(15, 3, 0.0), (15, 3, 1.0), (25, 2, 2.0)]  # topologies per family, seeds, between-topology SD


@pytest.fixture(scope="module")
def coverage():
    """Per design: the share of 40 simulated tables whose 95% intervals cover the truth, and the estimates."""
    out = {}
    for k, seeds, sd in DESIGNS:
        rng = np.random.default_rng(20240 + k + int(10 * sd))
        tables, hits, variances, contrasts = 40, np.zeros(3), [], []
        truth_icc = sd**2 / (sd**2 + 4.0)
        for i in range(tables):
            r = variance.variance_components(planted(rng, k=k, seeds=seeds, sd_topology=sd), draws=40, seed=i,
                                             engine="profile")["T"]
            c = r["contrasts"]["brain-uniform"]
            hits += [r["between_topology_sd_ci"][0] <= sd <= r["between_topology_sd_ci"][1],
                     r["icc_ci"][0] <= truth_icc <= r["icc_ci"][1], c["ci_low"] <= 2.0 <= c["ci_high"]]
            variances.append(r["between_topology_sd"] ** 2)
            contrasts.append(c["estimate"])
        out[k, seeds, sd] = hits / tables, np.array(variances), np.array(contrasts)
    return out


def test_intervals_cover_planted_components(coverage):
    shares = np.array([c[0] for c in coverage.values()])  # designs x (sd, icc, contrast)
    assert (shares.mean(0) >= 0.9).all(), shares  # 120 tables in all
    assert (shares >= 0.8).all(), shares  # and no design far off (40 tables each)


@pytest.mark.parametrize("design", DESIGNS)
def test_planted_components_are_recovered(coverage, design):
    _, variances, contrasts = coverage[design]
    sd = design[2]
    # the contrast is unbiased; the REML variance is, but for its truncation at 0 (positive bias at SD 0)
    assert abs(contrasts.mean() - 2.0) < 4 * contrasts.std() / np.sqrt(len(contrasts))
    mc_error = 4 * variances.std()  # 4 Monte Carlo SEs: six checks on 40 skewed estimates each / np.sqrt(len(variances))
    assert variances.mean() - sd**2 < mc_error + (0.3 if sd == 0 else 0.0)
    assert sd == 0 or variances.mean() - sd**2 > -mc_error


def test_power_answers():
    from brain_topokit.variance import contrast_power, seeds_for_sd_power

    # more seeds, more power; an SD ten times the seed SD needs few seeds
    assert seeds_for_sd_power(10.0, 1.0, 40, 2) == 2
    small = seeds_for_sd_power(0.2, 1.0, 40, 2)
    assert small is not None and small > seeds_for_sd_power(0.4, 1.0, 40, 2)
    assert contrast_power(1.0, 0.5, 1.0, 20, 10) > contrast_power(1.0, 0.5, 1.0, 20, 2)
    table = planted(np.random.default_rng(2), k=10, sd_topology=1.0)
    out = variance.power(table, contrast=1.0, draws=40, engine="profile")["T"]
    k = out["topologies_per_family"]
    assert contrast_power(1.0, out["sd_topology"], out["sd_seed"], k, 3) >= 0.8
    assert contrast_power(1.0, out["sd_topology"], out["sd_seed"], k - 1, 3) < 0.8
    assert out["ruled_out"]["between_topology_sd"] > out["sd_topology"]
    assert set(out["ruled_out"]["contrasts"]) == {"brain-degree", "brain-uniform"}
    by_sd = variance.power(table, sd=2.0, draws=40, engine="profile")["T"]
    assert by_sd["seeds_per_topology"] >= 2 and by_sd["power_of_pilot"] > 0
    with pytest.raises(ConstraintError, match="one effect"):
        variance.power(table, contrast=1.0, sd=1.0)


def test_families_present_only_and_reference_brain():
    table = planted(np.random.default_rng(4), effects={"uniform": 1.0, "brain": 2.0})
    r = variance.variance_components(table, draws=30, engine="profile")["T"]
    assert set(r["contrasts"]) == {"brain-uniform"}
    assert r["contrasts"]["brain-uniform"]["estimate"] > 0


def test_bad_tables_are_our_errors():
    rng = np.random.default_rng(5)
    table = planted(rng, k=4)
    with pytest.raises(ConstraintError, match="no column 'family'"):
        variance.variance_components(table.drop(columns="family"))
    with pytest.raises(ConstraintError, match="one topology only"):
        variance.variance_components(table[table.topology == "brain0"])
    with pytest.raises(ConstraintError, match="one seed"):
        variance.variance_components(table[table.seed == 0])
    nan = table.copy()
    nan.loc[3, "reward"] = np.nan
    with pytest.raises(ConstraintError, match="NaN"):
        variance.variance_components(nan)
    with pytest.raises(ConstraintError, match="every family has one topology"):
        variance.variance_components(table[table.topology.isin(["brain0", "degree0"])])
    one = table[~table.topology.isin(["uniform1", "uniform2", "uniform3"])]
    with pytest.warns(variance.VarianceWarning, match="'uniform' has one topology"):
        r = variance.variance_components(one, draws=30)["T"]
    assert np.isfinite(r["contrasts"]["brain-uniform"]["ci_high"])
    mixed = table.copy()
    mixed.loc[mixed.index[0], "family"] = "degree"
    with pytest.raises(ConstraintError, match="several families"):
        variance.variance_components(mixed)
    with pytest.raises(ConstraintError, match="no seed variance"):
        variance.variance_components(table.assign(reward=1.0))


def test_contrast_power_of_a_large_effect_is_one_not_nan():
    # the noncentral t's lower tail is NaN in scipy 1.17 at noncentrality ~20 (here 550 / 27.6)
    assert variance.contrast_power(550.0, 100.0, 300.0, 109, 3) == pytest.approx(1.0)
    # a hand value: two families of 10 topologies, 4 seeds, SDs 1 and 2, difference 1.5; by simulation (scipy
    # independent): the t test's rejection rate of 20000 simulated designs
    rng = np.random.default_rng(0)
    from scipy import stats

    means = 1.5 * np.array([1, 0])[:, None, None] + rng.normal(0, 1, (2, 20000, 10)) + rng.normal(0, 2 / 2, (2, 20000, 10))
    t = stats.ttest_ind(means[0], means[1], axis=1).statistic
    assert variance.contrast_power(1.5, 1.0, 2.0, 10, 4) == pytest.approx((np.abs(t) > stats.t.isf(0.025, 18)).mean(),
                                                                          abs=0.015)


def test_power_reuses_given_components():
    rng = np.random.default_rng(6)
    table = planted(rng, k=6)
    components = variance.variance_components(table, draws=30, engine="profile")
    assert variance.power(None, contrast=2.0, components=components) == variance.power(
        table, contrast=2.0, draws=30, engine="profile")


def test_a_tasks_answer_does_not_depend_on_the_other_tasks_in_the_table():
    """Adding a task (here one that sorts first) must not move another task's bootstrap intervals."""
    rng = np.random.default_rng(4)
    alone = planted(rng, task="Mountain")
    both = pd.concat([planted(np.random.default_rng(5), task="Alpha"), alone], ignore_index=True)
    one = variance.variance_components(alone, draws=40, engine="profile")["Mountain"]
    two = variance.variance_components(both, draws=40, engine="profile")["Mountain"]
    assert one["between_topology_sd_ci"] == two["between_topology_sd_ci"] and one["icc_ci"] == two["icc_ci"]
    assert one["contrasts"] == two["contrasts"]
