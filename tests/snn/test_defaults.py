"""ARS defaults learn in their budget: every task's default (and every per-family default) gives at
least 30 updates within 300k steps; train() warns when a budget allows fewer than 10."""

import warnings
from dataclasses import asdict

import pytest

from snn.errors import FewUpdatesWarning, UntunedDefaultWarning
from snn.policies import LinearPolicy, make_baseline
from snn.tasks import DEFAULT_BUDGET, MIN_DEFAULT_UPDATES, TASKS, WARN_UPDATES, ARSConfig, Protocol, get_task, updates_within
from snn.training import train


@pytest.mark.parametrize("name", sorted(TASKS))
def test_every_default_gives_at_least_30_updates_in_300k_steps(name):
    """30 for a default chosen by hand; 10 (no FewUpdatesWarning) for one a confirmation race chose, which
    measured its learning."""
    task = TASKS[name]
    configs = {"default": task.ars, **task.family_ars}
    for family, ars in configs.items():
        n = updates_within(ars, DEFAULT_BUDGET, task.max_episode_steps)
        # arithmetic: 2N episodes of at most max_episode_steps per update
        assert n == DEFAULT_BUDGET / (2 * ars.n_directions * task.max_episode_steps)
        raced = "/confirm/" in (task.provenance_of(family) or "")
        assert n >= (WARN_UPDATES if raced else MIN_DEFAULT_UPDATES), (name, family, ars, n)
        assert 1 <= ars.top_directions <= ars.n_directions


def test_family_defaults_are_picked_by_policy_kind():
    task = TASKS["HalfCheetah-v4"]
    assert task.ars_for("snn") == task.family_ars.get("snn", task.ars)
    assert task.ars_for("no-such-family") == task.ars


def test_the_old_paper_defaults_would_fail_the_arithmetic():
    # the ARS paper's HalfCheetah N=32 leaves ~4.7 updates in 300k steps: the check must be able to fail
    assert updates_within(ARSConfig(32, 4), DEFAULT_BUDGET, 1000) < MIN_DEFAULT_UPDATES


def _tracking_train(steps, n):
    from snn.tasks import Task
    from tests.support.envs import Tracking  # the 30-step toy task of the training tests

    task = Task("Tracking", "unused", ARSConfig(n, 1, 0.05, 0.05), max_episode_steps=30)
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        train(LinearPolicy(2, 1), task, seed=0, protocol=Protocol(steps=steps, eval_every=steps, eval_episodes=1,
                                                                   max_episode_steps=30),
              env_factory=Tracking, progress=False)
    return [w for w in caught if issubclass(w.category, FewUpdatesWarning)]


def test_few_updates_warning():
    few = _tracking_train(steps=2 * 4 * 30 * 9, n=4)     # 9 updates
    assert len(few) == 1 and "9.0 ARS updates" in str(few[0].message)
    assert not _tracking_train(steps=2 * 4 * 30 * 10, n=4)  # 10 updates: no warning


def test_train_uses_the_policy_familys_default():
    from snn.tasks import Task
    from tests.support.envs import Tracking

    family = ARSConfig(2, 1, 0.05, 0.05)
    task = Task("Tracking", "unused", ARSConfig(4, 2, 0.02, 0.03), max_episode_steps=30, family_ars={"linear": family})
    result = train(LinearPolicy(2, 1), task, seed=0, protocol=Protocol(steps=600, eval_every=600, eval_episodes=1,
                                                                        max_episode_steps=30),
                   env_factory=Tracking, progress=False)
    assert result.config["ars"]["n_directions"] == 2 and result.config["ars"]["step_size"] == 0.05


def test_a_default_without_provenance_warns_naming_the_command_that_tunes_it():
    for task in TASKS.values():
        for family in ("snn", "mlp", "lstm", "linear"):
            with warnings.catch_warnings(record=True) as caught:
                warnings.simplefilter("always")
                task.warn_if_untuned(family)
            untuned = [w for w in caught if issubclass(w.category, UntunedDefaultWarning)]
            assert bool(untuned) == (task.provenance_of(family) is None)
            if untuned:
                assert f"topokit study tune --tasks {task.name} --architectures" in str(untuned[0].message)
    # the getting-started task has a tuned default for every family: a first run does not warn
    assert all(TASKS["MountainCarContinuous-v0"].provenance_of(f) for f in ("snn", "mlp", "lstm", "linear"))


def test_train_warns_only_when_it_uses_an_untuned_default():
    task = get_task("HalfCheetah-v4")
    assert task.provenance_of("linear") is None
    short = Protocol(steps=200, eval_every=200, eval_episodes=1, max_episode_steps=20)
    policy = make_baseline("linear", *task.spaces())
    with pytest.warns(UntunedDefaultWarning, match="linear family on HalfCheetah-v4"):
        train(policy, task, protocol=short, progress=False)
    with warnings.catch_warnings():
        warnings.simplefilter("error", UntunedDefaultWarning)
        train(policy, task, protocol=short, progress=False, ars=ARSConfig(2, 1, 0.02, 0.03))


def test_a_default_from_a_confirmation_stage_is_that_races_winner():
    """A default whose provenance cites races (docs/study/tuning*/confirm/<task>/<family>[-kinds].json) has
    each cited race's winning setting, exactly: the hand-copied values in snn/tasks.py match the records."""
    import json
    import re

    from tests.support.paths import ROOT

    cited = 0
    for task in TASKS.values():
        for family in ("snn", "mlp", "lstm"):
            for found in re.finditer(r"(docs/study/tuning[\w-]*/confirm/[\w.-]+)/(\w+)(-kinds)?\.json",
                                     task.provenance_of(family) or ""):
                assert found.group(2) == family, (task.name, family, found.group(0))
                race = json.loads((ROOT / found.group(0)).read_text())
                assert race["task"] == task.name.replace("-v5", "-v4")   # -v5 shares -v4's defaults
                assert race.get("weighting", "rows") == ("kinds" if found.group(3) else "rows"), found.group(0)
                assert race["candidates"][race["winner"]]["ars"] == asdict(task.ars_for(family)), (task.name, family)
                cited += 1
    assert cited >= 8   # MountainCar's and HalfCheetah's three families, their snn races weighted by kind
