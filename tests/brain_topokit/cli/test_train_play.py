"""`topokit train` and `topokit play`: train one network into a run folder (resumable), play it back with the
rewards of the training evaluation, film it; each bad input one line and exit 2, nothing half-written."""

import json
import re
import sys

import numpy as np
import pytest

from topokit.files import read_checked_json

from brain_topokit.cli.main import main
from snn import SNNPolicy, TrainedPolicy, load_policy, play, save_policy
from snn.training import TrainResult
from tests.support.graphs import small_layered, two_path_layered

TRAIN = ["--steps", "1200", "--eval-every", "600", "--eval-episodes", "3", "--directions", "2", "--top-directions",
         "1", "--seed", "2", "--quiet"]


@pytest.fixture(scope="module")
def run_folder(tmp_path_factory):
    """A MountainCar run of a 5-neuron SNN: 1 ARS update, evaluations of 3 episodes."""
    folder = tmp_path_factory.mktemp("train")
    small_layered().save(folder / "g.json")
    with pytest.warns(UserWarning, match="barely learn"):
        assert main(["train", str(folder / "g.json"), "--out", str(folder / "run"), *TRAIN]) == 0
    return folder / "run"


@pytest.fixture(scope="module")
def cheetah_policy(tmp_path_factory):
    """An untrained SNN on HalfCheetah-v4 whose evaluation episodes last 2 steps (for the video)."""
    policy = SNNPolicy.from_graph(two_path_layered(), 17, 6)
    trained = TrainedPolicy(policy, policy.init_params(0), np.zeros(17), np.ones(17), "HalfCheetah-v4", seed=0,
                            config={"protocol": {"eval_episodes": 2, "max_episode_steps": 2}})
    return save_policy(trained, tmp_path_factory.mktemp("cheetah") / "policy.npz")


def _refused(capsys, argv, expected):
    assert main(argv) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and err[0].startswith(f"topokit {argv[0]}: error: ") and expected in err[0], err


def test_train_writes_the_run_and_play_gives_the_evaluation_rewards(run_folder, capsys):
    assert sorted(p.name for p in run_folder.iterdir()) == ["policy.npz", "result.json", "train.ckpt.npz"]
    result = TrainResult.from_dict(read_checked_json(run_folder / "result.json"))
    trained = load_policy(run_folder)
    assert trained.task == "MountainCarContinuous-v0" and trained.seed == 2 and trained.eval_episodes == 3
    assert np.array_equal(trained.theta, result.theta) and trained.final_mean == result.final_mean
    played = play(trained)
    assert played.mean == result.final_mean == result.eval_mean[-1]  # the same episodes, bit for bit
    assert main(["play", str(run_folder)]) == 0
    out = capsys.readouterr().out
    rewards = [float(r) for r in re.findall(r"episode \d \(seed \d+\): reward (-?[\d.]+)", out)]
    assert np.allclose(rewards, played.returns, atol=1e-4) and len(rewards) == 3
    assert f"the final evaluation of training: {result.final_mean:.4f}" in out
    assert f"mean reward {result.final_mean:.4f} over 3 episodes" in out


def test_train_again_resumes_from_its_checkpoint(run_folder, capsys):
    before = json.loads((run_folder / "result.json").read_text())["record"]
    with pytest.warns(UserWarning, match="barely learn"):
        assert main(["train", str(run_folder.parent / "g.json"), "--out", str(run_folder), *TRAIN]) == 0
    after = json.loads((run_folder / "result.json").read_text())["record"]
    assert after.pop("wall_s") - before.pop("wall_s") < 0.5  # nothing trained again
    assert after == before  # a finished run answers from its checkpoint: the same result
    assert f"final evaluation {before['eval_mean'][-1]:.4f}" in capsys.readouterr().out


def test_train_refuses_what_it_cannot_train(capsys, tmp_path):
    _refused(capsys, ["train", "ppo", "--out", str(tmp_path / "run")], "not the SB3 baseline 'ppo'")
    (tmp_path / "a_file").write_text("x")
    _refused(capsys, ["train", "linear", "--out", str(tmp_path / "a_file"), "--steps", "100"], "is a file; give a folder")
    assert not (tmp_path / "run").exists()


def _damage(path, how):
    data = path.read_bytes()
    if how == "truncated":
        path.write_bytes(data[: len(data) // 2])
    else:  # edited: one parameter changed, the stored checksum kept
        import io

        with np.load(path) as archive:
            arrays = {k: archive[k] for k in archive.files}
        arrays["theta"] = arrays["theta"] + 1.0
        buf = io.BytesIO()
        np.savez_compressed(buf, **arrays)
        path.write_bytes(buf.getvalue())


@pytest.mark.parametrize("how, expected", [("truncated", "cannot be read as a policy file"),
                                           ("edited", "fails its checksum")])
def test_play_refuses_a_damaged_policy_file(run_folder, tmp_path, capsys, how, expected):
    path = tmp_path / "policy.npz"
    path.write_bytes((run_folder / "policy.npz").read_bytes())
    _damage(path, how)
    _refused(capsys, ["play", str(path)], expected)


def test_play_refuses_another_task(run_folder, capsys):
    _refused(capsys, ["play", str(run_folder), "--task", "HalfCheetah-v4"],
             "trained on MountainCarContinuous-v0, not HalfCheetah-v4")


def test_play_refuses_a_video_of_a_task_without_mujoco(run_folder, capsys, tmp_path):
    _refused(capsys, ["play", str(run_folder), "--video", str(tmp_path / "v.mp4")], "is not a MuJoCo task")
    assert not list(tmp_path.iterdir())


def test_play_refuses_a_video_onto_a_folder_or_into_an_unwritable_place(cheetah_policy, capsys, tmp_path):
    _refused(capsys, ["play", str(cheetah_policy), "--video", str(tmp_path)], f"--video {tmp_path} is a folder")
    (tmp_path / "a_file").write_text("x")
    _refused(capsys, ["play", str(cheetah_policy), "--video", str(tmp_path / "a_file" / "v.mp4")],
             "--video's folder")
    assert [p.name for p in tmp_path.iterdir()] == ["a_file"]


def test_play_refuses_a_video_without_a_renderer(cheetah_policy, capsys, tmp_path, monkeypatch):
    pytest.importorskip("imageio_ffmpeg", reason="the video extra: without it play names the extra first")
    import snn.playback

    monkeypatch.delenv("MUJOCO_GL", raising=False)
    monkeypatch.setattr(snn.playback, "_find_library", lambda name: None)  # neither EGL nor OSMesa installed
    _refused(capsys, ["play", str(cheetah_policy), "--video", str(tmp_path / "v.mp4")], "no offscreen renderer")
    monkeypatch.setenv("MUJOCO_GL", "glx")
    _refused(capsys, ["play", str(cheetah_policy), "--video", str(tmp_path / "v.mp4")], "MUJOCO_GL='glx' is not")
    assert not list(tmp_path.iterdir())  # nothing half-written
    assert "episode 1" not in capsys.readouterr().out


def test_play_refuses_a_video_without_the_video_extra(cheetah_policy, capsys, tmp_path, monkeypatch):
    monkeypatch.setitem(sys.modules, "imageio_ffmpeg", None)
    _refused(capsys, ["play", str(cheetah_policy), "--video", str(tmp_path / "v.mp4")], "brain-topokit[video]")
    assert not list(tmp_path.iterdir())


def _renderer_or_skip():
    import snn.playback

    pytest.importorskip("imageio_ffmpeg", reason="the video extra (imageio-ffmpeg) is not installed")
    try:
        snn.playback.offscreen_backend()
    except Exception as exc:  # RendererError
        pytest.skip(f"no offscreen renderer on this machine: {exc}")


def test_play_films_the_episodes_into_an_mp4(cheetah_policy, capsys, tmp_path):
    _renderer_or_skip()
    import imageio.v2 as imageio

    video = tmp_path / "play.mp4"
    code = main(["play", str(cheetah_policy), "--video", str(video)])
    if code == 2 and "offscreen renderer" in (err := capsys.readouterr().err):
        pytest.skip(f"the offscreen renderer does not work here: {err.strip()}")
    assert code == 0
    with imageio.get_reader(video) as reader:
        frames = [frame for frame in reader]
    assert len(frames) == 2 * 3 and frames[0].shape == (480, 480, 3) and frames[0].std() > 0  # reset + 2 steps each
    assert [p.name for p in tmp_path.iterdir()] == ["play.mp4"]  # no temporary file left
    trained = load_policy(cheetah_policy)  # filming does not change the episodes
    filmed = play(trained, episodes=1, video=tmp_path / "small.mp4", width=64, height=64)
    assert filmed.returns[0] == play(trained).returns[0] and filmed.video.is_file()
