"""Play a trained policy (:func:`snn.load_policy`): noise-free episodes with the training evaluation's
seeds, optionally filmed with MuJoCo's offscreen renderer into an MP4 (``snn.play``).

The episodes are those of the evaluation in :func:`snn.train`: the reset seeds
``episode_seeds(seed, 2, 0, n)`` (the first ``n`` of every evaluation's), the final parameters and
normaliser, no reward shift, the protocol's episode limit, all episodes in lockstep in one
:class:`snn.RolloutWorker` batch. So with as many episodes as an evaluation has, the rewards are
the final evaluation's, bit for bit, and their mean is :attr:`snn.TrainResult.final_mean`.

Filming renders every environment after its reset and after every step (``render_mode="rgb_array"``, from the
model's tracking camera ``track``, so the body stays in the frame;
the dynamics are the same, so the rewards are too), each episode streamed into its own MP4, then
the episodes are joined one after the other (ffmpeg's concat, no re-encoding) into a temporary file
moved into place: a failure leaves nothing half-written. The renderer is ``$MUJOCO_GL`` when set,
else EGL when its library is found, else OSMesa; none: :class:`snn.errors.RendererError`. The MP4
writer is imageio with imageio-ffmpeg (the ``video`` extra: ``pip install 'brain-topokit[video]'``).
"""

from __future__ import annotations

import ctypes.util
import os
import subprocess
import tempfile
import warnings
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from topokit.errors import ConstraintError
from topokit.files import atomic_path

from snn.errors import RendererError

OFFSCREEN = {"egl": "EGL", "osmesa": "OSMesa"}
TRACKING_CAMERA = "track"  # the camera of HalfCheetah's and the Humanoids' models that follows the body (trackcom)
VIDEO_EXTRA = "pip install 'brain-topokit[video]'"


@dataclass(frozen=True)
class PlayResult:
    """What :func:`play` played (frozen), one entry per episode.

    Parameters
    ----------
    seeds : numpy.ndarray
        ``(n,)`` int64 reset seeds.
    returns : numpy.ndarray
        ``(n,)`` episode rewards (no reward shift).
    lengths : numpy.ndarray
        ``(n,)`` int64 steps played.
    video : pathlib.Path or None
        The MP4 written, if any.

    Examples
    --------
    >>> import numpy as np
    >>> from snn import PlayResult
    >>> PlayResult(np.array([7, 8]), np.array([1.0, 3.0]), np.array([10, 10])).mean
    2.0
    """

    seeds: np.ndarray
    returns: np.ndarray
    lengths: np.ndarray
    video: Path | None = None

    @property
    def mean(self) -> float:
        """Mean episode reward."""
        return float(self.returns.mean())


def _find_library(name: str):
    return ctypes.util.find_library(name)


def offscreen_backend() -> str:
    """The MuJoCo offscreen renderer to use: ``$MUJOCO_GL`` when set (``egl`` or ``osmesa``), else EGL
    when its library is found, else OSMesa; raises :class:`RendererError` when there is none."""
    chosen = os.environ.get("MUJOCO_GL")
    if chosen:
        if chosen.lower() not in OFFSCREEN:
            raise RendererError(f"MUJOCO_GL={chosen!r} is not an offscreen renderer of MuJoCo; set MUJOCO_GL=egl or "
                                "MUJOCO_GL=osmesa (or unset it to pick the one this machine has)")
        return chosen.lower()
    for backend, library in OFFSCREEN.items():
        if _find_library(library):
            return backend
    raise RendererError("no offscreen renderer for the video: MuJoCo needs EGL or OSMesa and neither library is "
                        "installed; install one (Debian/Ubuntu: apt-get install libegl1 libegl-mesa0 libgl1-mesa-dri, "
                        "or libosmesa6) or play without --video")


def _writer_module():
    try:
        import imageio.v2 as imageio
        import imageio_ffmpeg
    except ImportError as exc:
        raise RendererError(f"writing an MP4 needs imageio and imageio-ffmpeg ({exc.name} is missing): "
                            f"{VIDEO_EXTRA}") from None
    return imageio, imageio_ffmpeg


def check_video(task, video) -> Path:
    """``video`` as an MP4 path that :func:`play` can write for ``task``, checked before anything is played:
    a MuJoCo task, not a folder, a writable folder, the writer installed, an offscreen renderer."""
    import gymnasium as gym

    from snn.tasks import get_task

    task = get_task(task)
    entry = str(gym.spec(task.env_id).entry_point)
    if "mujoco" not in entry:
        raise ConstraintError(f"a video is rendered with MuJoCo's offscreen renderer, and {task.name} is not a MuJoCo "
                              "task; play it without a video")
    video = Path(video)
    if video.is_dir():
        raise ConstraintError(f"the video {video} is a folder; give a file name (e.g. {video / 'play.mp4'})")
    if video.suffix.lower() != ".mp4":
        raise ConstraintError(f"the video {video} must be an .mp4 file")
    parent = video.parent if str(video.parent) else Path(".")
    if not parent.is_dir() or not os.access(parent, os.W_OK | os.X_OK):
        raise ConstraintError(f"the video's folder {parent} is not a writable folder; give a writable place")
    _writer_module()
    offscreen_backend()
    return video


class _Filming:
    """An :mod:`snn.envbatch` batch whose environments are rendered after every reset and step, frame by
    frame into one writer per row (episode)."""

    def __init__(self, inner, writers):
        self.inner, self.writers = inner, writers

    def __getattr__(self, name):
        return getattr(self.inner, name)

    def _film(self, rows):
        for i in rows:
            self.writers[i].append_data(self.inner.envs[i].render())

    def reset(self, seeds):
        obs = self.inner.reset(seeds)
        try:
            self._film(range(len(seeds)))
        except RendererError:
            raise
        except Exception as exc:  # the GL libraries answer with many types (ImportError, RuntimeError, OSError, ...)
            raise RendererError(f"MuJoCo's offscreen renderer (MUJOCO_GL={os.environ.get('MUJOCO_GL')}) does not work "
                                f"here ({type(exc).__name__}: {exc}); install EGL (apt-get install libegl1 "
                                "libegl-mesa0 libgl1-mesa-dri) or OSMesa (libosmesa6), or play without --video") from None
        return obs

    def step(self, rows, actions):
        out = self.inner.step(rows, actions)
        self._film(rows)
        return out


def _render_factory(task, width: int, height: int):
    def make():
        import gymnasium as gym

        from snn.tasks import _drop_native_stderr_lines

        with _drop_native_stderr_lines("settotalmass"), warnings.catch_warnings():
            warnings.filterwarnings("ignore", message=".*is out of date", category=DeprecationWarning)
            return gym.make(task.env_id, render_mode="rgb_array", width=width, height=height,
                            camera_name=TRACKING_CAMERA, **task.env_kwargs).unwrapped
    return make


def play(trained, episodes: int | None = None, *, task=None, video=None, width: int = 480, height: int = 480,
         max_steps: int | None = None) -> PlayResult:
    """Play noise-free episodes of a trained policy with the training evaluation's seeds, optionally filmed.

    Parameters
    ----------
    trained : TrainedPolicy
        What :func:`snn.load_policy` returned.
    episodes : int, optional
        Episodes to play (the first seeds of the evaluation). Default: as many as each evaluation of
        training had (the rewards are then the final evaluation's).
    task : str, optional
        The task to play on; refused unless it is the policy's (default: the policy's).
    video : str or os.PathLike, optional
        An ``.mp4`` to write: every episode, one after the other, rendered by MuJoCo offscreen.
    width, height : int, default 480
        Frame size of the video (multiples of 16 encode without resizing).
    max_steps : int, optional
        Episode limit. Default: the evaluation's.

    Returns
    -------
    PlayResult
        Seeds, rewards and lengths of the episodes, and the video's path.

    Raises
    ------
    topokit.errors.ConstraintError
        Another task than the policy's, fewer than one episode, or a video that cannot be written
        (a folder, an unwritable place, not a MuJoCo task).
    snn.errors.RendererError
        No offscreen renderer, or the ``video`` extra missing.

    Examples
    --------
    A linear policy pushing along the velocity, played for the first two evaluation seeds:

    >>> import numpy as np
    >>> from snn import LinearPolicy, TrainedPolicy, play
    >>> trained = TrainedPolicy(LinearPolicy(2, 1), np.array([0.0, 10.0]), np.zeros(2), np.ones(2),
    ...                         "MountainCarContinuous-v0", config={"protocol": {"max_episode_steps": 50}})
    >>> played = play(trained, episodes=2)
    >>> played.lengths.tolist(), bool(played.returns[0] == play(trained, episodes=1).returns[0])
    ([50, 50], True)
    >>> play(trained, task="HalfCheetah-v4")
    Traceback (most recent call last):
    ...
    topokit.errors.ConstraintError: this policy was trained on MountainCarContinuous-v0, not HalfCheetah-v4; play it on MountainCarContinuous-v0 (leave out the task)
    """
    from snn.ars import episode_seeds
    from snn.rollout import RolloutWorker
    from snn.tasks import get_task

    own = get_task(trained.task)
    if task is not None and get_task(task).name != own.name:
        raise ConstraintError(f"this policy was trained on {own.name}, not {get_task(task).name}; play it on "
                              f"{own.name} (leave out the task)")
    n = trained.eval_episodes if episodes is None else int(episodes)
    if n < 1:
        raise ConstraintError(f"episodes must be 1 or more, got {n}")
    seeds = episode_seeds(trained.seed, 2, 0, n)
    limit = trained.max_episode_steps if max_steps is None else int(max_steps)
    params = np.repeat(np.asarray(trained.theta, np.float64)[None], n, 0)
    if video is None:
        worker = RolloutWorker(trained.policy, own)
        try:
            batch = worker.run(params, seeds, trained.obs_mean, trained.obs_std, max_steps=limit)
        finally:
            worker.close()
        return PlayResult(seeds, batch.returns, batch.lengths)
    video = check_video(own, video)
    os.environ["MUJOCO_GL"] = offscreen_backend()
    imageio, imageio_ffmpeg = _writer_module()
    with tempfile.TemporaryDirectory(prefix=f".{video.stem}.", dir=video.parent) as tmp:
        parts = [Path(tmp) / f"episode{i}.mp4" for i in range(n)]
        worker = RolloutWorker(trained.policy, own, env_factory=_render_factory(own, width, height))
        writers = []
        try:
            fps = worker.envs.envs[0].metadata.get("render_fps") or 30
            writers = [imageio.get_writer(p, fps=fps, codec="libx264", quality=7) for p in parts]
            worker.envs = _Filming(worker.envs, writers)
            batch = worker.run(params, seeds, trained.obs_mean, trained.obs_std, max_steps=limit)
        finally:
            for w in writers:
                w.close()
            worker.close()
        with atomic_path(video) as out:
            if n == 1:
                os.replace(parts[0], out)
            else:
                listing = Path(tmp) / "episodes.txt"
                listing.write_text("".join(f"file '{p.name}'\n" for p in parts))
                subprocess.run([imageio_ffmpeg.get_ffmpeg_exe(), "-loglevel", "error", "-y", "-f", "concat",
                                "-safe", "0", "-i", str(listing), "-c", "copy", str(out)], check=True,
                               capture_output=True)
    return PlayResult(seeds, batch.returns, batch.lengths, video)
