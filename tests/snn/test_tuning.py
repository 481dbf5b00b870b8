"""snn.tune: a short optuna study on MountainCarContinuous, resumption from SQLite storage, bad input."""

import sqlite3

import pytest

optuna = pytest.importorskip("optuna")

from topokit.errors import ConstraintError, UnknownNameError

from snn.tasks import ARSConfig, Protocol
from snn.tuning import check_storage, suggest, tune

SHORT = Protocol(steps=2000, eval_every=1000, eval_episodes=1, max_episode_steps=200)
SPACE = {"step_size": (0.01, 0.1, "log"), "noise": [0.1, 0.3]}


def test_two_trials_then_resume_from_storage(tmp_path):
    storage = f"sqlite:///{tmp_path / 'study.db'}"
    kw = dict(n_trials=2, steps=2000, seeds=(1000,), space=SPACE, storage=storage, study_name="mc",
              ars=ARSConfig(4, 2, 0.02, 0.3), protocol=SHORT, progress=False)
    study = tune("linear", "MountainCarContinuous-v0", **kw)
    assert len(study.trials) == 2 and all(t.state.name == "COMPLETE" for t in study.trials)
    first = [t.params for t in study.trials]
    assert all(0.01 <= p["step_size"] <= 0.1 and p["noise"] in (0.1, 0.3) for p in first)
    assert study.best_trial.user_attrs["ars"]["n_directions"] == 4
    # resuming with n_trials=3 runs exactly one more trial and keeps the stored ones
    again = tune("linear", "MountainCarContinuous-v0", **{**kw, "n_trials": 3})
    assert len(again.trials) == 3 and [t.params for t in again.trials[:2]] == first
    # n_trials already reached: nothing runs
    assert len(tune("linear", "MountainCarContinuous-v0", **{**kw, "n_trials": 3}).trials) == 3
    # a different setting under the same study name is refused, the study is untouched
    with pytest.raises(ConstraintError, match="another setting"):
        tune("linear", "MountainCarContinuous-v0", **{**kw, "n_trials": 4, "steps": 4000})
    assert len(optuna.load_study(study_name="mc", storage=storage).trials) == 3


def test_a_study_tuned_by_two_processes_at_once_stops_at_n_trials(tmp_path):
    storage = f"sqlite:///{tmp_path / 'study.db'}"
    kw = dict(steps=2000, seeds=(1000,), space=SPACE, storage=storage, study_name="mc",
              ars=ARSConfig(4, 2, 0.02, 0.3), protocol=SHORT, progress=False)
    other = []

    def another_process(study, trial):  # finishes two trials of the same study meanwhile
        if not other:
            for value in (1.0, 2.0):
                other.append(study.add_trial(optuna.trial.create_trial(
                    params={"step_size": 0.05, "noise": 0.1}, distributions=study.trials[0].distributions,
                    value=value)))

    study = tune("linear", "MountainCarContinuous-v0", n_trials=4, callback=another_process, **kw)
    ours = [t for t in study.trials if "seed1000" in t.user_attrs]
    assert len(other) == 2 and len(ours) == 2 and len(study.trials) == 4   # not 4 of its own


def _running_elsewhere(storage_url, name):
    """A trial of study ``name`` started now by "another process": RUNNING, with a fresh heartbeat."""
    storage = optuna.storages.RDBStorage(storage_url, heartbeat_interval=60)
    trial = optuna.load_study(study_name=name, storage=storage).ask()
    storage.record_heartbeat(trial._trial_id)
    return trial.number


def test_a_trial_running_in_another_process_holds_its_place_in_the_plan(tmp_path):
    storage = f"sqlite:///{tmp_path / 'study.db'}"
    kw = dict(steps=2000, seeds=(1000,), space=SPACE, storage=storage, study_name="mc",
              ars=ARSConfig(4, 2, 0.02, 0.3), protocol=SHORT, progress=False)
    tune("linear", "MountainCarContinuous-v0", n_trials=1, **kw)
    running = _running_elsewhere(storage, "mc")
    study = tune("linear", "MountainCarContinuous-v0", n_trials=2, **kw)   # 1 finished + 1 running: none to start
    assert [t.state.name for t in study.trials] == ["COMPLETE", "RUNNING"] and study.trials[1].number == running


def test_a_silent_running_trial_is_failed_and_its_place_trained_again(tmp_path, monkeypatch):
    import time

    import snn.tuning

    storage = f"sqlite:///{tmp_path / 'study.db'}"
    kw = dict(steps=2000, seeds=(1000,), space=SPACE, storage=storage, study_name="mc",
              ars=ARSConfig(4, 2, 0.02, 0.3), protocol=SHORT, progress=False)
    tune("linear", "MountainCarContinuous-v0", n_trials=1, **kw)
    _running_elsewhere(storage, "mc")
    monkeypatch.setattr(snn.tuning, "STALE_AFTER_S", 1)
    time.sleep(2.5)                                        # its process died: no heartbeat for over 1 s
    study = tune("linear", "MountainCarContinuous-v0", n_trials=2, **kw)
    assert [t.state.name for t in study.trials] == ["COMPLETE", "FAIL", "COMPLETE"]
    assert study.trials[2].system_attrs["retry_history"] == [1]   # the silent trial, run again


def test_an_interrupted_trial_is_run_again_from_its_first_unfinished_seed(tmp_path, monkeypatch):
    """Ctrl-C during a trial's second seed: the trial fails (its first seed's value kept); the next tune()
    runs it again with its parameters, trains only the second seed and gets the uninterrupted value."""
    import snn.training

    kw = dict(n_trials=1, steps=2000, seeds=(1000, 1001), space=SPACE, ars=ARSConfig(4, 2, 0.02, 0.3),
              protocol=SHORT, pruner="none", study_name="mc", progress=False)
    calls = []
    real = snn.training.train

    def interrupted_once(*args, **kwargs):
        calls.append(kwargs["seed"])
        if calls == [1000, 1001]:
            raise KeyboardInterrupt
        return real(*args, **kwargs)

    monkeypatch.setattr(snn.training, "train", interrupted_once)
    storage = f"sqlite:///{tmp_path / 'study.db'}"
    with pytest.raises(KeyboardInterrupt):
        tune("linear", "MountainCarContinuous-v0", storage=storage, **kw)
    failed = optuna.load_study(study_name="mc", storage=storage).trials[0]
    assert failed.state.name == "FAIL" and failed.user_attrs["interrupted"] and "seed1001" not in failed.user_attrs
    study = tune("linear", "MountainCarContinuous-v0", storage=storage, **kw)
    assert calls == [1000, 1001, 1001]                      # seed 1000 not trained again
    retry = study.trials[1]
    assert retry.state.name == "COMPLETE" and retry.params == failed.params
    assert retry.system_attrs["retry_history"] == [0] and not retry.user_attrs["interrupted"]
    alone = tune("linear", "MountainCarContinuous-v0", storage=f"sqlite:///{tmp_path / 'alone.db'}", **kw)
    assert retry.value == alone.trials[0].value              # training is deterministic in (parameters, seed)
    again = tune("linear", "MountainCarContinuous-v0", storage=storage, **{**kw, "n_trials": 2})
    assert len(again.trials) == 3 and "retry_history" not in again.trials[2].system_attrs   # retried once only


def test_a_trial_stopped_more_often_than_retries_still_finishes(tmp_path, monkeypatch):
    """A plan that lives across sessions is stopped at each one: a stop is not the trial's fault, so a
    trial stopped RETRIES + 2 times (each stop during its first seed) is queued again every time and
    finishes at the value an unstopped run gets (the cap is for trials whose process dies silently)."""
    import optuna

    import snn.training
    from snn.tuning import RETRIES

    kw = dict(n_trials=1, steps=2000, seeds=(1000,), space=SPACE, ars=ARSConfig(4, 2, 0.02, 0.3),
              protocol=SHORT, pruner="none", study_name="mc", progress=False)
    stops, real = [RETRIES + 2], snn.training.train

    def stopped(*args, **kwargs):
        if stops[0]:
            stops[0] -= 1
            raise KeyboardInterrupt
        return real(*args, **kwargs)

    monkeypatch.setattr(snn.training, "train", stopped)
    storage = f"sqlite:///{tmp_path / 'study.db'}"
    for _ in range(RETRIES + 2):
        with pytest.raises(KeyboardInterrupt):
            tune("linear", "MountainCarContinuous-v0", storage=storage, **kw)
    study = tune("linear", "MountainCarContinuous-v0", storage=storage, **kw)
    assert [t.state.name for t in study.trials] == ["FAIL"] * (RETRIES + 2) + ["COMPLETE"]
    assert study.trials[-1].system_attrs["retry_history"] == list(range(RETRIES + 2))
    assert {str(t.params) for t in study.trials} == {str(study.trials[0].params)}
    alone = tune("linear", "MountainCarContinuous-v0", storage=f"sqlite:///{tmp_path / 'alone.db'}", **kw)
    assert study.trials[-1].value == alone.trials[0].value
    assert optuna.load_study(study_name="mc", storage=storage).best_trial.number == RETRIES + 2


def test_snn_graph_tunes_a_policy_parameter(tmp_path):
    from atlas.presets import net46

    study = tune(net46(), "MountainCarContinuous-v0", n_trials=1, steps=2000, space={"input_scale": (0.5, 2.0)},
                 ars=ARSConfig(4, 2, 0.02, 0.3), protocol=SHORT, progress=False)
    assert 0.5 <= study.best_params["input_scale"] <= 2.0


def test_bad_input_is_refused(tmp_path):
    base = dict(n_trials=1, steps=2000, ars=ARSConfig(4, 2, 0.02, 0.3), protocol=SHORT, progress=False)
    with pytest.raises(UnknownNameError, match="tuning parameter 'step_sise'.*step_size"):
        tune("linear", "MountainCarContinuous-v0", space={"step_sise": (0.01, 0.1)}, **base)
    with pytest.raises(UnknownNameError, match="tuning parameter 'hidden'"):
        tune("linear", "MountainCarContinuous-v0", space={"hidden": [8, 16]}, **base)
    with pytest.raises(ConstraintError, match="search space is empty"):
        tune("linear", "MountainCarContinuous-v0", space={}, **base)
    with pytest.raises(ConstraintError, match="low < high"):
        tune("linear", "MountainCarContinuous-v0", space={"noise": (0.3, 0.1)}, **base)
    with pytest.raises(ConstraintError, match="smaller than one ARS update"):
        tune("linear", "MountainCarContinuous-v0", space=SPACE, **{**base, "steps": 1000})
    with pytest.raises(ConstraintError, match="smaller than one ARS update"):   # N up to the smallest choice
        tune("linear", "MountainCarContinuous-v0", space={"n_directions": [6, 8]}, **base)


def test_a_storage_file_that_is_not_an_optuna_database_is_refused_and_kept(tmp_path):
    text = tmp_path / "notes.db"
    text.write_text("not a database")
    with pytest.raises(ConstraintError, match="not an SQLite database"):
        tune("linear", "MountainCarContinuous-v0", n_trials=1, steps=2000, space=SPACE,
             storage=f"sqlite:///{text}", ars=ARSConfig(4, 2, 0.02, 0.3), protocol=SHORT, progress=False)
    assert text.read_text() == "not a database"
    other = tmp_path / "other.db"
    con = sqlite3.connect(other)
    con.execute("create table results (x real)")
    con.execute("insert into results values (1.5)")
    con.commit()
    con.close()
    with pytest.raises(ConstraintError, match="without optuna's tables"):
        check_storage(f"sqlite:///{other}")
    con = sqlite3.connect(other)
    assert con.execute("select name from sqlite_master").fetchall() == [("results",)]
    assert con.execute("select x from results").fetchall() == [(1.5,)]
    con.close()
    check_storage(f"sqlite:///{tmp_path / 'new.db'}")          # a new file is fine


def test_enqueued_points_run_first_and_unknown_ones_are_refused(tmp_path):
    kw = dict(n_trials=1, steps=2000, space=SPACE, ars=ARSConfig(4, 2, 0.02, 0.3), protocol=SHORT, progress=False)
    study = tune("linear", "MountainCarContinuous-v0", enqueue=[{"step_size": 0.05, "noise": 0.3}], **kw)
    assert study.trials[0].params == {"step_size": 0.05, "noise": 0.3}
    with pytest.raises(UnknownNameError, match="enqueued tuning parameter 'alpha'"):
        tune("linear", "MountainCarContinuous-v0", enqueue=[{"alpha": 0.05}], **kw)


def test_train_on_eval_sees_the_learning_curve_and_leaves_it_unchanged():
    from snn.policies import LinearPolicy
    from snn.training import train

    seen = []
    args = dict(seed=3, ars=ARSConfig(4, 2, 0.02, 0.3), protocol=SHORT, progress=False)
    with_cb = train(LinearPolicy(2, 1), "MountainCarContinuous-v0", on_eval=lambda *row: seen.append(row), **args)
    plain = train(LinearPolicy(2, 1), "MountainCarContinuous-v0", **args)
    assert [s for s, _, _ in seen] == with_cb.eval_steps.tolist() and len(seen) >= 2
    assert [m for _, m, _ in seen] == with_cb.eval_mean.tolist() == plain.eval_mean.tolist()


TINY_PPO = {"n_steps": 64, "batch_size": 32, "n_epochs": 1}  # fixed: one 64-step rollout per evaluation
PPO_PROTOCOL = Protocol(steps=128, eval_every=64, eval_episodes=1, max_episode_steps=20)


def test_ppo_trials_are_train_sb3_runs_with_the_sampled_options():
    pytest.importorskip("stable_baselines3")
    from snn.sb3 import train_sb3

    space = {"learning_rate": (1e-4, 1e-3, "log"), "clip_range": [0.1, 0.3]}
    study = tune("ppo", "MountainCarContinuous-v0", n_trials=2, steps=128, space=space, policy_kwargs=TINY_PPO,
                 protocol=PPO_PROTOCOL, seeds=(1000,), progress=False)
    assert [t.state.name for t in study.trials] == ["COMPLETE", "COMPLETE"]
    best = study.best_trial
    options = best.user_attrs["options"]
    assert options == {**TINY_PPO, **best.params} and 1e-4 <= options["learning_rate"] <= 1e-3
    # the trial's value is the final evaluation of that very run (SB3 on one CPU thread is deterministic)
    rerun = train_sb3("ppo", "MountainCarContinuous-v0", seed=1000, protocol=PPO_PROTOCOL, options=options)
    assert best.value == pytest.approx(rerun.final_mean) and list(rerun.eval_steps) == [0, 64, 128]


def test_ppo_tuning_bad_input():
    pytest.importorskip("stable_baselines3")
    with pytest.raises(UnknownNameError, match="tuning parameter 'step_size'"):  # an ARS parameter
        tune("ppo", "MountainCarContinuous-v0", n_trials=1, steps=128, space={"step_size": (0.01, 0.1)})
    with pytest.raises(ConstraintError, match="trained by SB3"):
        tune("ppo", "MountainCarContinuous-v0", n_trials=1, steps=128, ars=ARSConfig())
    with pytest.raises(UnknownNameError, match="policy_kwargs"):
        tune("recurrent-ppo", "MountainCarContinuous-v0", n_trials=1, steps=128, policy_kwargs={"n_step": 64})
    from snn.sb3 import train_sb3

    with pytest.raises(UnknownNameError, match="did you mean 'n_steps'"):
        train_sb3("ppo", "MountainCarContinuous-v0", options={"n_step": 64})


def _asha_keeps(value, competing):
    """Asynchronous successive halving's promotion rule, written out (reduction factor 2, maximise):
    keep a trial whose value is among the best half of the values that reached the rung (itself
    included); of fewer than two, only the best."""
    ranked = sorted(competing, reverse=True)
    return value >= ranked[max(len(ranked) // 2 - 1, 0)]


def test_halving_pruner_follows_successive_halving_over_seeds(tmp_path):
    seeds = (1000, 1001, 1002)
    study = tune("linear", "MountainCarContinuous-v0", n_trials=8, steps=2000, seeds=seeds, space=SPACE,
                 ars=ARSConfig(4, 2, 0.02, 0.3), protocol=SHORT, pruner="halving", startup_trials=8,
                 progress=False)
    reached = {1: [], 2: []}           # rung (seeds done) -> mean rewards of the trials that reached it
    n_pruned = 0
    for t in study.trials:              # trials ran one after another, in this order
        values = [t.user_attrs[f"seed{s}"] for s in seeds if f"seed{s}" in t.user_attrs]
        for k in (1, 2):
            if len(values) < k:
                break
            mean = sum(values[:k]) / k
            reached[k].append(mean)
            kept = _asha_keeps(mean, reached[k])
            assert kept == (len(values) > k), (t.number, k, values, reached[k])
            if not kept:
                break
        assert (t.state.name == "PRUNED") == (len(values) < 3)
        n_pruned += t.state.name == "PRUNED"
        if t.state.name == "COMPLETE":
            assert t.value == pytest.approx(sum(values) / 3)
    assert n_pruned >= 2 and study.user_attrs["setting"]["pruner"] == "halving"


def test_resume_with_another_seed_set_names_the_difference(tmp_path):
    storage = f"sqlite:///{tmp_path / 'study.db'}"
    kw = dict(n_trials=1, steps=2000, space=SPACE, storage=storage, study_name="mc",
              ars=ARSConfig(4, 2, 0.02, 0.3), protocol=SHORT, progress=False)
    tune("linear", "MountainCarContinuous-v0", seeds=(1000,), **kw)
    with pytest.raises(ConstraintError, match=r"seeds: stored \[1000\], given \[1000, 1001\]"):
        tune("linear", "MountainCarContinuous-v0", seeds=(1000, 1001), **kw)
    with pytest.raises(ConstraintError, match=r"pruner: stored None, given 'halving'"):
        tune("linear", "MountainCarContinuous-v0", seeds=(1000,), pruner="halving", **kw)


def test_min_aggregate_is_the_worst_seed_and_prunes_on_it(tmp_path):
    seeds = (1000, 1001)
    study = tune("linear", "MountainCarContinuous-v0", n_trials=5, steps=2000, seeds=seeds, space=SPACE,
                 ars=ARSConfig(4, 2, 0.02, 0.3), protocol=SHORT, pruner="halving", aggregate="min",
                 startup_trials=5, progress=False)
    reached = []
    for t in study.trials:
        values = [t.user_attrs[f"seed{s}"] for s in seeds if f"seed{s}" in t.user_attrs]
        reached.append(values[0])                       # rung 1: the worst (only) seed so far
        assert (len(values) == 2) == _asha_keeps(values[0], reached)
        if t.state.name == "COMPLETE":
            assert t.value == min(values)
    assert study.user_attrs["setting"]["aggregate"] == "min"


def test_a_trial_with_fewer_directions_than_the_base_keeps_b_within_n():
    """The Humanoids' base is N = b = 4: a trial's N = 2 must take b = round(fraction x 2), not fail on the
    base's b = 4 (it crashed the first Humanoid plan at its second trial)."""
    space = {"n_directions": optuna.distributions.CategoricalDistribution((2, 4)),
             "top_fraction": optuna.distributions.CategoricalDistribution((0.5, 1.0)),
             "noise": optuna.distributions.FloatDistribution(0.003, 0.1, log=True)}
    base = ARSConfig(4, 4, 0.02, 0.0075, reward_shift=5.0)
    for n, fraction, b in ((2, 1.0, 2), (2, 0.5, 1), (4, 0.5, 2), (4, 1.0, 4)):
        ars, extra = suggest(optuna.trial.FixedTrial({"n_directions": n, "top_fraction": fraction, "noise": 0.01}),
                             space, base)
        assert (ars.n_directions, ars.top_directions, ars.noise, ars.step_size, ars.reward_shift) == \
            (n, b, 0.01, 0.02, 5.0)
        assert extra == {}


def test_a_point_proposed_again_takes_its_twins_result_without_training(tmp_path, monkeypatch):
    """A space of one point: every trial after the first is its twin (training is deterministic in the
    parameters and seed), so it takes the first one's per-seed values and value and trains nothing."""
    import snn.training

    calls = []
    real = snn.training.train
    monkeypatch.setattr(snn.training, "train", lambda *a, **k: calls.append(k["seed"]) or real(*a, **k))
    study = tune("linear", "MountainCarContinuous-v0", n_trials=3, steps=2000, seeds=(1000, 1001),
                 space={"noise": [0.3]}, ars=ARSConfig(4, 2, 0.02, 0.3), protocol=SHORT, pruner="none",
                 storage=f"sqlite:///{tmp_path / 's.db'}", progress=False)
    first, *twins = study.trials
    assert calls == [1000, 1001]
    assert all(t.value == first.value and t.user_attrs["twin_of"] == 0 for t in twins)
    assert all(t.user_attrs["seed1001"] == first.user_attrs["seed1001"] for t in twins)


def test_a_resumed_study_samples_from_a_seed_of_its_history(tmp_path):
    """Two resumptions of one study, one trial each: the second proposes a new point, not the first one's
    again (a sampler restarted from the same seed over a similar history would)."""
    storage = f"sqlite:///{tmp_path / 's.db'}"
    kw = dict(steps=2000, seeds=(1000,), space={"step_size": (0.01, 0.1, "log")}, ars=ARSConfig(4, 2, 0.02, 0.3),
              protocol=SHORT, storage=storage, study_name="mc", progress=False, startup_trials=10)
    tune("linear", "MountainCarContinuous-v0", n_trials=1, **kw)
    study = tune("linear", "MountainCarContinuous-v0", n_trials=2, **kw)
    assert study.trials[0].params != study.trials[1].params
    assert "twin_of" not in study.trials[1].user_attrs
