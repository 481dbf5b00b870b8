"""snn.sb3_state: an interrupted PPO / RecurrentPPO run resumes from its checkpoint bit for bit."""

import textwrap

import numpy as np
import pytest

pytest.importorskip("stable_baselines3")
pytest.importorskip("sb3_contrib")

from snn.errors import CheckpointError  # noqa: E402
from snn.sb3 import train_sb3  # noqa: E402
from snn.scoring import score  # noqa: E402
from snn.tasks import Protocol  # noqa: E402
from tests.support.kill9 import kill_after_first_checkpoint  # noqa: E402

# episodes of at most 50 steps in chunks of 64: every checkpoint falls in mid-episode
PROTOCOL = Protocol(steps=192, eval_every=64, eval_episodes=1, max_episode_steps=50)
TINY = {"n_steps": 32, "batch_size": 16, "n_epochs": 2}


class Interrupted(Exception):
    pass


def interrupt_at(step):
    def on_eval(steps, mean, std):
        if steps >= step:
            raise Interrupted
    return on_eval


def assert_same_run(a, b):
    assert np.array_equal(a.theta, b.theta)
    assert np.array_equal(a.eval_mean, b.eval_mean) and np.array_equal(a.eval_steps, b.eval_steps)
    assert np.array_equal(a.obs_mean, b.obs_mean) and np.array_equal(a.obs_std, b.obs_std)


@pytest.mark.parametrize("kind, task, normalize", [
    ("ppo", "MountainCarContinuous-v0", True), ("ppo", "Humanoid-v4", True),
    ("recurrent-ppo", "MountainCarContinuous-v0", True), ("recurrent-ppo", "Humanoid-v4", True),
    ("ppo", "HalfCheetah-v4", False)])
def test_a_resumed_run_equals_the_uninterrupted_one(kind, task, normalize, tmp_path):
    """The model, the optimiser, VecNormalize (or SB3's Monitor without it), the LSTM states, the
    MuJoCo state in mid-episode and the global random generators all carry over: the same parameters
    and curve as one run straight through (which itself checkpoints without changing its course)."""
    options = {**TINY, "normalize": normalize}
    plain = train_sb3(kind, task, seed=3, protocol=PROTOCOL, options=options)
    straight = train_sb3(kind, task, seed=3, protocol=PROTOCOL, options=options, checkpoint=tmp_path / "straight.npz")
    path = tmp_path / "resumed.npz"
    with pytest.raises(Interrupted):
        train_sb3(kind, task, seed=3, protocol=PROTOCOL, options=options, checkpoint=path, on_eval=interrupt_at(128))
    resumed = train_sb3(kind, task, seed=3, protocol=PROTOCOL, options=options, checkpoint=path)
    assert_same_run(straight, plain)
    assert_same_run(resumed, plain)
    assert resumed.train_steps == plain.train_steps == 192


def test_a_checkpoint_of_another_configuration_is_refused(tmp_path):
    path = tmp_path / "run.npz"
    with pytest.raises(Interrupted):
        train_sb3("ppo", "MountainCarContinuous-v0", seed=0, protocol=PROTOCOL, options=TINY, checkpoint=path,
                  on_eval=interrupt_at(64))
    with pytest.raises(CheckpointError, match="another configuration"):
        train_sb3("ppo", "MountainCarContinuous-v0", seed=1, protocol=PROTOCOL, options=TINY, checkpoint=path)


SCRIPT = textwrap.dedent("""
    import sys
    from snn.scoring import score
    from snn.tasks import Protocol
    score(["ppo"], seeds=[0], protocol=Protocol(steps=3200, eval_every=64, eval_episodes=1,
          max_episode_steps=50), cache_dir=sys.argv[1], progress=False,
          snn_options={"sb3": {"n_steps": 32, "batch_size": 16, "n_epochs": 2}})
""")


def test_score_resumes_an_sb3_job_killed_with_sigkill(tmp_path):
    killed, clean = tmp_path / "killed", tmp_path / "clean"
    kill_after_first_checkpoint(SCRIPT, killed, timeout=120, settle=0.5)
    protocol = Protocol(steps=3200, eval_every=64, eval_episodes=1, max_episode_steps=50)
    options = {"sb3": {"n_steps": 32, "batch_size": 16, "n_epochs": 2}}
    resumed = score(["ppo"], seeds=[0], protocol=protocol, cache_dir=killed, progress=False,
                    snn_options=options).results[0][0]
    fresh = score(["ppo"], seeds=[0], protocol=protocol, cache_dir=clean, progress=False,
                  snn_options=options).results[0][0]
    assert_same_run(resumed, fresh)
    assert not list(killed.glob("*.ckpt.npz")), "a finished job's checkpoint is removed"
