"""snn.trial_sampler.TrialSeededSampler: two processes tuning one study never propose the same points from
one seed (the collision the Humanoid tuning plan met), and a trial's proposal depends only on the study's
history and the trial's number."""

from __future__ import annotations

from functools import partial

import optuna
import pytest

from snn.trial_sampler import TrialSeededSampler
from snn.tuning import _open_study

DISTS = {"x": optuna.distributions.FloatDistribution(0.01, 1.0, log=True),
         "n": optuna.distributions.CategoricalDistribution([2, 4, 8])}


def _process(storage):
    """What one `topokit study tune` process does: open the study (new: one enqueued trial)."""
    optuna.logging.set_verbosity(optuna.logging.WARNING)
    return _open_study(storage, "s", {"plan": 1}, DISTS, [{"x": 0.5, "n": 4}],
                       sampler=TrialSeededSampler(partial(optuna.samplers.TPESampler, n_startup_trials=3), seed=0),
                       pruner=optuna.pruners.NopPruner())


def _two_processes(storage):
    """A creates the study and trains its enqueued trial; B opens it meanwhile, at the same trial count, and
    starts one; A finishes and starts its next. (Seeded once per process by the trials stored, both samplers
    had seed 1: A's second trial was B's first.) Then both go on for a few trials each, in turn."""
    a = _process(storage)
    t0 = a.ask(DISTS)
    b = _process(storage)
    trials = [t0, b.ask(DISTS)]
    a.tell(t0, 1.0)
    for k in range(8):
        study = (a, b)[k % 2]
        trials.append(study.ask(DISTS))
        study.tell(trials[-2], float(len(trials)) % 3)
    return [t.params for t in trials]


def test_two_processes_on_one_study_propose_distinct_points(tmp_path):
    params = _two_processes(f"sqlite:///{tmp_path / 'a.db'}")
    assert params[0] == {"x": 0.5, "n": 4}
    xs = [p["x"] for p in params]
    assert len(set(xs)) == len(xs)          # the float never repeats; a repeated seed would repeat it


def test_a_proposal_depends_on_the_history_and_the_trial_number_only(tmp_path):
    assert _two_processes(f"sqlite:///{tmp_path / 'a.db'}") == _two_processes(f"sqlite:///{tmp_path / 'b.db'}")


def test_each_trial_uses_the_seed_plus_its_number():
    seeds = []

    def make(seed):
        seeds.append(seed)
        return optuna.samplers.RandomSampler(seed=seed)

    study = optuna.create_study(sampler=TrialSeededSampler(make, seed=100))
    for _ in range(3):
        trial = study.ask()
        trial.suggest_float("x", 0, 1)
        study.tell(trial, 0.0)
    assert seeds == [100, 101, 102]
    assert study.trials[2].params["x"] == pytest.approx(optuna.samplers.RandomSampler(seed=102).sample_independent(
        study, study.trials[2], "x", optuna.distributions.FloatDistribution(0, 1)))
