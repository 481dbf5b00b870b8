"""Racing topologies by reward (snn.race): the statistics against scipy/statsmodels and hand cases,
the paired-seed bookkeeping, the error rate on simulated races, a real MountainCar race with broken
candidates, resuming from the cache, and the bad inputs."""

from __future__ import annotations

import dataclasses
import importlib

import numpy as np
import pytest
from scipy import stats

from topokit.errors import ConstraintError

from snn.racing import mean_ci, ocba_targets, paired_p, race, race_scores
from snn.tasks import ARSConfig, Protocol
from tests.support.graphs import two_path_layered


def simulated(means, sd, seed=0, calls=None):
    """evaluate({name: seeds}) of candidates with known mean rewards: reward = mean + sd * noise, one
    draw per (name, seed), the same draw whenever that job is asked for again."""
    rng = np.random.default_rng(seed)
    drawn = {}

    def evaluate(plan):
        if calls is not None:
            calls.append({n: tuple(s) for n, s in plan.items()})
        for n, seeds in plan.items():
            for s in seeds:
                drawn.setdefault((n, s), means[n] + sd * rng.standard_normal())
        return {n: [drawn[n, s] for s in seeds] for n, seeds in plan.items()}

    return evaluate


def test_paired_p_is_scipys_one_sided_paired_t():
    a, b = np.array([3.0, 5.0, 4.0, 6.0]), np.array([2.5, 4.0, 4.5, 5.0])
    assert paired_p(a, b) == pytest.approx(stats.ttest_rel(a, b, alternative="greater").pvalue)
    assert paired_p([2.0, 2.0], [1.0, 1.0]) == 0.0 and paired_p([1.0, 1.0], [1.0, 1.0]) == 1.0


def test_mean_ci_is_the_student_t_interval():
    x = np.array([1.0, 2.0, 4.0])
    low, high = mean_ci(x, 0.9)
    half = stats.t.ppf(0.95, 2) * x.std(ddof=1) / np.sqrt(3)
    assert (low, high) == pytest.approx((x.mean() - half, x.mean() + half))


def test_ocba_targets_by_hand():
    """Chen et al. 2000 with a common noise level: N_i ∝ 1/Δ_i², N_best = sqrt(Σ N_i²)."""
    targets = ocba_targets({"a": 10.0, "b": 9.0, "c": 0.0}, 100)
    w = {"b": 1.0, "c": 1 / 100, "a": np.sqrt(1 + 1 / 100**2)}
    assert targets == pytest.approx({n: 100 * v / sum(w.values()) for n, v in w.items()})
    tied = ocba_targets({"a": 5.0, "b": 5.0, "c": 4.0}, 10)  # a tie asks for (almost) everything on the tied pair
    assert tied["a"] + tied["b"] == pytest.approx(10, rel=1e-6) and tied["c"] < 1e-6
    equal = ocba_targets(dict.fromkeys("abc", 7.0), 9)  # all tied: finite, the first as leader, the rest alike
    assert equal["b"] == pytest.approx(equal["c"]) and equal["a"] == pytest.approx(np.sqrt(2) * equal["b"])


def test_seeds_go_to_the_leader_and_its_closest_rival():
    means = {"best": 100.0, "close": 97.0, "far": 40.0, "farther": 30.0}
    result = race(simulated(means, 10.0, seed=3), list(means), steps_per_job=1, budget=60, min_seeds=2, rounds=4)
    n = {name: len(r) for name, r in result.rewards.items()}
    assert min(n["best"], n["close"]) > max(n["far"], n["farther"]) and n["far"] == n["farther"] == 2
    assert result.env_steps_total == 60


def test_a_clear_winner_is_separated_and_losers_cost_less():
    means = {"best": 100.0, "mid": 60.0, "bad": 10.0, "worse": 0.0}
    calls = []
    result = race(simulated(means, 5.0, calls=calls), list(means), steps_per_job=1000, budget=80_000,
                  confidence=0.95, min_seeds=3)
    assert result.winner == "best" and result.separated
    ranking = result.ranking()
    assert ranking.candidate.tolist() == ["best", "mid", "bad", "worse"] and ranking["rank"].tolist() == [1, 2, 3, 4]
    assert set(ranking.columns) >= {"candidate", "rank", "n_seeds", "env_steps", "final_mean", "ci_low", "ci_high",
                                    "eliminated_round"}
    assert pd_isna(ranking.eliminated_round[0]) and ranking.eliminated_round[1:].notna().all()
    # paired bookkeeping: every candidate got a prefix of one seed order, no job was asked for twice
    asked = [(n, s) for plan in calls for n, seeds in plan.items() for s in seeds]
    assert len(asked) == len(set(asked))
    for name, rewards in result.rewards.items():
        assert [s for n, s in asked if n == name] == list(result.seeds[:len(rewards)])
    assert result.env_steps_total == len(asked) * 1000 <= 80_000
    assert result.decision() == {"winner": "best", "separated": True, "confidence": 0.95, "test": result.test,
                                      "env_steps_total": result.env_steps_total, "rounds": len(result.rounds),
                                      "candidates": 4}


def pd_isna(x) -> bool:
    import pandas as pd

    return bool(pd.isna(x))


def test_ties_are_not_separated_and_the_budget_holds():
    means = dict.fromkeys("abcd", 50.0)
    result = race(simulated(means, 10.0, seed=1), list(means), steps_per_job=10, budget=1000, confidence=0.95)
    assert not result.separated and result.env_steps_total <= 1000


def test_simulated_error_rate_beats_uniform_seeds_at_the_same_budget():
    """40 simulated races of 12 candidates (means N(1500, 250), seed sd 30% of the mean): picking the best
    mean of 10 seeds each vs racing with the same number of jobs. Racing spends the seeds on the close
    contenders, so it must find the true best at least as often."""
    rng = np.random.default_rng(2024)
    wrong_uniform = wrong_race = 0
    names = [f"c{i}" for i in range(12)]
    for trial in range(40):
        means = dict(zip(names, rng.normal(1500, 250, len(names))))
        evaluate = simulated(means, 450.0, seed=trial)
        best = max(means, key=means.get)
        uniform = [np.mean(r) for r in evaluate(dict.fromkeys(names, range(10))).values()]
        wrong_uniform += names[int(np.argmax(uniform))] != best
        result = race(evaluate, names, steps_per_job=1, budget=120, min_seeds=2, seeds=range(100, 220))
        wrong_race += result.winner != best
    assert wrong_race <= wrong_uniform


def test_bad_input():
    ev = simulated({"a": 1.0, "b": 2.0}, 1.0)
    with pytest.raises(ConstraintError, match="at least two candidates"):
        race(ev, [], steps_per_job=1, budget=10)
    with pytest.raises(ConstraintError, match=r"distinct; repeated: \['a'\]"):
        race(ev, ["a", "a", "b"], steps_per_job=1, budget=100)
    with pytest.raises(ConstraintError, match="smaller than one round: 2 candidates x 2 seeds x 10 steps = 40"):
        race(ev, ["a", "b"], steps_per_job=10, budget=39)
    with pytest.raises(ConstraintError, match="rounds must be a whole number >= 1, got 0"):
        race(ev, ["a", "b"], steps_per_job=1, budget=100, rounds=0)
    for bad in (0, 1, 1.5, -0.1):
        with pytest.raises(ConstraintError, match="confidence must be a number > 0 and < 1"):
            race(ev, ["a", "b"], steps_per_job=1, budget=100, confidence=bad)


def test_race_scores_builds_each_policy_once_and_matches_score(tmp_path, monkeypatch):
    """Every entry's policy is built (and calibrated) once per race, not once per round, and every job
    of the race is the job snn.score trains for that (entry, seed), the MLP sized by the first SNN entry
    throughout."""
    scoring = importlib.import_module("snn.scoring")

    built = []
    real = scoring.build_policy
    monkeypatch.setattr(scoring, "build_policy", lambda entry, *a: built.append(getattr(entry, "name", entry)) or real(entry, *a))
    entries = {"g1": two_path_layered("g1"), "g2": two_path_layered("g2", 3.0), "mlp": "mlp"}
    options = dict(protocol=Protocol(steps=4000, eval_every=4000, eval_episodes=1), ars=ARSConfig(1, 1, 0.02, 0.3),
                   progress=False)
    result, runs = race_scores(entries, "MountainCarContinuous-v0", budget=48_000, rounds=3,
                               cache_dir=tmp_path / "race", **options)
    assert len(result.rounds) >= 2 and sorted(built) == ["g1", "g2", "mlp"]
    table = scoring.score(entries, "MountainCarContinuous-v0", seeds=max(map(len, result.rewards.values())),
                          cache_dir=tmp_path / "score", **options)
    for name, results in zip(table.names, table.results):
        for seed, reward in zip(result.seeds, result.rewards[name]):
            assert reward == results[seed].final_mean
            assert np.array_equal(runs[name, seed].theta, results[seed].theta)


# -- a real race -----------------------------------------------------------------------------------
def broken(net, name):
    """``net`` without the edges into its motor neurons: no path from input to motor, so the action
    never depends on the observation."""
    motor = np.array([layer == "motor" for layer in net.layers])
    keep = ~motor[net.targets]
    return dataclasses.replace(net, sources=net.sources[keep], targets=net.targets[keep], weights=net.weights[keep],
                               signs=net.signs[keep], name=name)


@pytest.mark.slow
def test_mountaincar_race_ranks_broken_networks_last_and_resumes(tmp_path):
    import atlas

    net46 = atlas.presets.net46()
    entries = {"NET-46": net46, "linear": "linear", "NET-46 cut": broken(net46, "NET-46 cut"),
               "NET-49 cut": broken(atlas.presets.net49(), "NET-49 cut")}
    protocol = Protocol(steps=60_000, eval_every=60_000, eval_episodes=2)
    options = dict(ars=ARSConfig(8, 4, 0.02, 0.3), cache_dir=tmp_path, progress=False, jobs=2)
    rounds = []

    def stop_after_round_one(partial):
        rounds.append(partial.rounds[-1])
        raise KeyboardInterrupt  # as if the search was killed after its first round

    with pytest.raises(KeyboardInterrupt):
        race_scores(entries, "MountainCarContinuous-v0", budget=720_000, min_seeds=2, protocol=protocol,
                    on_round=stop_after_round_one, **options)
    finished = {p.name: p.stat().st_mtime_ns for p in tmp_path.glob("*.json")}
    assert len(finished) == 8  # round 1: 4 candidates x 2 seeds, each job cached
    result, runs = race_scores(entries, "MountainCarContinuous-v0", budget=720_000, min_seeds=2, protocol=protocol,
                               **options)
    assert all(tmp_path.joinpath(n).stat().st_mtime_ns == t for n, t in finished.items())  # reused, not retrained
    ranking = result.ranking()
    assert set(ranking.candidate[-2:]) == {"NET-46 cut", "NET-49 cut"}
    leader = ranking.candidate[0]
    assert all(result.env_steps(b) < result.env_steps(leader) for b in ("NET-46 cut", "NET-49 cut"))
    assert result.rounds[0].means == rounds[0].means  # the same jobs, the same numbers
    again, _ = race_scores(entries, "MountainCarContinuous-v0", budget=720_000, min_seeds=2, protocol=protocol,
                           **options)
    assert again.decision() == result.decision() and again.ranking().equals(ranking)
    assert set(runs) == {(n, s) for n, r in result.rewards.items() for s in result.seeds[:len(r)]}
