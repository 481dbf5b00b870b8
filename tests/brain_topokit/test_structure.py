"""brain_topokit.structure: input -> motor paths by hand, the regression against synthetic data with a
known answer, and a run that resumes from its rewards table instead of retraining."""

from __future__ import annotations

import numpy as np
import pandas as pd
import pytest

from topokit import LayeredGraph

from brain_topokit import structure


def test_input_motor_paths_by_hand():
    # in0 -> h -> m0 (2 edges), in1 -> m0 (1 edge), nothing reaches m1
    lg = LayeredGraph(("in0", "in1", "h", "m0", "m1"), ("input", "input", "hidden", "motor", "motor"),
                      [0, 2, 1], [2, 3, 3], [1.0, 1.0, 1.0], [1, 1, 1])
    mean, connected = structure.input_motor_paths(lg)
    assert mean == pytest.approx(1.5) and connected == pytest.approx(0.5)


def synthetic(n_topologies=30, seeds=3, slope=1.0, seed=0):
    """Rewards that depend on motif5 only (plus noise shared within a topology and per seed)."""
    rng = np.random.default_rng(seed)
    names = [f"t{i}" for i in range(n_topologies)]
    feats = pd.DataFrame({"topology": names, **{c: rng.normal(size=n_topologies) for c in structure.FEATURES}})
    topo_noise = dict(zip(names, rng.normal(0, 0.3, n_topologies)))
    rows = [{"topology": n, "task": "T", "seed": s, "steps": 1, "auc": 0.0,
             "final_mean": slope * float(feats.set_index("topology").motif5[n]) + topo_noise[n] + rng.normal(0, 0.5)}
            for n in names for s in range(seeds)]
    return pd.DataFrame(rows), feats


def test_fit_finds_the_planted_slope_and_nothing_else():
    rewards, feats = synthetic()
    fitted = structure.fit(rewards, feats, permutations=2000).set_index("feature")
    assert fitted.loc["motif5", "slope_sd"] > 0.6 and fitted.loc["motif5", "p_holm"] < 0.05
    others = fitted.drop(index="motif5")
    assert (others.p_holm > 0.05).mean() >= 0.9  # Holm keeps the chance findings out
    assert (fitted.p_holm >= fitted.p_permutation - 1e-12).all()
    assert (fitted.n_topologies == 30).all() and (fitted.n_jobs == 90).all()
    lines = structure.claims(fitted.reset_index())
    assert "motif 5 helps" in lines[0] and "agrees in sign" in lines[0] and ": significant" in lines[0]


def test_the_fast_permutation_t_is_statsmodels_cluster_robust_t():
    import statsmodels.api as sm

    rng = np.random.default_rng(3)
    groups = np.repeat(np.arange(15), 4)
    y, x = rng.normal(size=60), rng.normal(size=60) + 0.1 * groups
    fitted = sm.OLS(y, sm.add_constant(structure._z(x))).fit(cov_type="cluster", cov_kwds={"groups": groups})
    assert structure.cluster_t(y, x, groups)[0] == pytest.approx(fitted.tvalues[1], rel=1e-10)


def test_cluster_robust_errors_are_wider_than_naive_ones_for_repeated_seeds():
    """Seeds of one topology share its noise: treating 90 jobs as independent would overstate the evidence."""
    import statsmodels.api as sm

    rewards, feats = synthetic(slope=0.0, seeds=6)
    data = rewards.merge(feats, on="topology")
    x = sm.add_constant(structure._z(data.motif5.to_numpy()))
    naive = sm.OLS(structure._z(data.final_mean.to_numpy()), x).fit()
    fitted = structure.fit(rewards, feats, permutations=10).set_index("feature")
    assert fitted.loc["motif5", "se_cluster"] > naive.bse[1]


def test_run_resumes_from_the_rewards_table(tmp_path, monkeypatch):
    lg = LayeredGraph(tuple("abcdef"), ("input", "input", "hidden", "hidden", "motor", "motor"),
                      [0, 1, 2, 3, 2], [2, 3, 4, 5, 5], [1.0, 0.5, 2.0, 0.3, 1.0], [1, -1, 1, 1, -1], name="g")
    topologies = {"g": lg, "g null0": lg}
    from snn.tasks import ARSConfig, Protocol

    protocol = Protocol(steps=1000, eval_every=1000, eval_episodes=1)
    kwargs = dict(seeds=2, protocol=protocol, ars=ARSConfig(2, 1, 0.02, 0.3), progress=False, cache_dir=tmp_path / "c")
    first = structure.run(topologies, ["MountainCarContinuous-v0"], tmp_path / "out", **kwargs)
    assert len(first) == 4 and set(first.topology) == {"g", "g null0"}

    def no_training(*args, **kw):
        raise AssertionError("a finished job was trained again")

    import sys

    monkeypatch.setattr(sys.modules["snn.scoring"], "score", no_training)
    again = structure.run(topologies, ["MountainCarContinuous-v0"], tmp_path / "out", **kwargs)
    pd.testing.assert_frame_equal(again, first, check_dtype=False)
    assert (tmp_path / "out" / "features.csv").is_file()
