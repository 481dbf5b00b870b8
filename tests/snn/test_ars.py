"""ARS V2-t update, toy objective of known optimum, normaliser, hill-climber, policy layouts."""

import numpy as np
import pytest

from topokit.errors import ConstraintError

from snn import ars
from snn.hillclimb import HillClimb
from snn.normalize import ObsStats
from snn.policies import LinearPolicy, LSTMPolicy, MLPPolicy, hidden_size_for, make_baseline
from snn.tasks import ARSConfig


def test_update_hand_computed():
    cfg = ARSConfig(n_directions=3, top_directions=2, step_size=0.5, noise=0.1)
    deltas = np.array([[1.0, 0.0], [0.0, 1.0], [1.0, 1.0]])
    r_plus, r_minus = np.array([1.0, 5.0, 0.0]), np.array([3.0, 1.0, 0.5])
    # max(r+, r-) = 3, 5, 0.5 -> top 2 = directions 1 and 0
    used = np.array([5.0, 1.0, 1.0, 3.0])
    step = (5 - 1) * deltas[1] + (1 - 3) * deltas[0]
    expected = 0.5 / (2 * used.std()) * step
    theta, sigma = ars.update(np.zeros(2), deltas, r_plus, r_minus, cfg)
    assert sigma == pytest.approx(used.std())
    assert np.allclose(theta, expected)


def test_update_skips_when_returns_are_equal():
    cfg = ARSConfig(2, 2, 0.1, 0.1)
    theta, sigma = ars.update(np.ones(3), np.ones((2, 3)), [1.0, 1.0], [1.0, 1.0], cfg)
    assert sigma == 0 and np.array_equal(theta, np.ones(3))


def test_ars_finds_the_optimum_of_a_quadratic():
    optimum = np.array([1.0, -2.0, 0.5, 3.0, 0.0])
    objective = lambda p: -((p - optimum) ** 2).sum(axis=1)
    cfg = ARSConfig(n_directions=8, top_directions=4, step_size=0.02, noise=0.05)
    theta = ars.maximize(objective, np.zeros(5), cfg, iterations=800, seed=0)
    assert np.linalg.norm(theta - optimum) < 0.01


def test_ars_is_deterministic_per_seed():
    objective = lambda p: -(p ** 2).sum(axis=1)
    cfg = ARSConfig(4, 2, 0.1, 0.1)
    a = ars.maximize(objective, np.ones(3), cfg, 10, seed=7)
    b = ars.maximize(objective, np.ones(3), cfg, 10, seed=7)
    c = ars.maximize(objective, np.ones(3), cfg, 10, seed=8)
    assert np.array_equal(a, b) and not np.array_equal(a, c)


def test_antithetic_pairs_share_episode_seeds():
    opt = ars.ARS(ARSConfig(4, 2, 0.1, 0.1), seed=3)
    params, seeds = opt.propose(np.zeros(2), 0)
    assert params.shape == (8, 2) and np.array_equal(seeds[:4], seeds[4:])
    assert np.allclose(params[:4], -params[4:])


@pytest.mark.parametrize("fields, named", [
    (dict(n_directions=4, top_directions=5), "top_directions"), (dict(noise=0.0), "noise"),
    (dict(n_directions=0), "n_directions"), (dict(step_size=float("nan")), "step_size"),
    (dict(noise=float("inf")), "noise"), (dict(n_directions=2.5), "n_directions"), (dict(step_size="0.1"), "step_size"),
])
def test_a_bad_ars_config_cannot_be_made(fields, named):
    """--directions 0 once failed inside every job (ZeroDivisionError), --step-size nan trained to 0.00."""
    with pytest.raises(ConstraintError, match=f"^{named} must be"):
        ARSConfig(**fields)


def test_observation_stats_match_numpy():
    rng = np.random.default_rng(0)
    chunks = [rng.normal(3.0, 2.0, (rng.integers(1, 50), 4)) for _ in range(6)]
    stats = ObsStats.empty(4)
    for c in chunks:
        stats = stats.merge(len(c), c.sum(0), (c * c).sum(0))
    data = np.concatenate(chunks)
    assert stats.count == len(data)
    assert np.allclose(stats.mean, data.mean(0)) and np.allclose(stats.std, data.std(0))
    assert np.array_equal(ObsStats.empty(2).std, np.ones(2))


def test_hillclimb_keeps_only_improvements():
    hc = HillClimb(ARSConfig(noise=0.5), seed=0, episodes=4, worst=2)
    theta0 = np.zeros(3)
    p0, seeds = hc.propose(theta0, 0)          # iteration 0 scores theta itself
    assert np.array_equal(p0, np.zeros((4, 3))) and len(set(seeds.tolist())) == 4
    t1 = hc.update(theta0, np.array([4.0, 1.0, 3.0, 2.0]))   # mean of worst 2 = 1.5 > -inf
    assert hc.best == 1.5
    p1, _ = hc.propose(t1, 1)
    assert not np.allclose(p1[0], t1)
    t2 = hc.update(t1, np.array([0.0, 1.0, 5.0, 5.0]))       # 0.5 < 1.5: rejected
    assert t2 is t1 and hc.best == 1.5
    p2, _ = hc.propose(t2, 2)
    t3 = hc.update(t2, np.array([2.0, 3.0, 9.0, 9.0]))       # 2.5 > 1.5: accepted
    assert np.array_equal(t3, p2[0]) and hc.best == 2.5


def test_baseline_parameter_counts_and_layouts():
    assert LinearPolicy(17, 6).n_params == 102
    mlp = MLPPolicy(17, 6, hidden=10)
    assert mlp.n_params == 10 * 17 + 10 + 6 * 10 + 6
    lstm = LSTMPolicy(17, 6, hidden=5)
    assert lstm.n_params == 4 * 5 * (17 + 5 + 1) + 6 * 5 + 6
    h = hidden_size_for("mlp", 1026, 17, 6)
    assert abs(MLPPolicy(17, 6, h).n_params - 1026) <= 17 + 1 + 6
    assert isinstance(make_baseline("lstm", 17, 6, n_params=1026), LSTMPolicy)
    theta = mlp.init_params(0)
    assert np.array_equal(mlp.pack(**mlp.unpack(theta)), theta)


def test_recurrent_baseline_batched_equals_single():
    lstm = LSTMPolicy(3, 2, hidden=4)
    rng = np.random.default_rng(0)
    params = lstm.init_params(0) + 0.3 * rng.standard_normal((5, lstm.n_params))
    obs = rng.standard_normal((6, 5, 3))
    batched, singles = lstm.controller(params), [lstm.controller(p) for p in params]
    for t in range(6):
        a = batched.act(obs[t])
        for b in range(5):
            assert np.allclose(a[b], singles[b].act(obs[t, b:b + 1])[0], atol=1e-6)
