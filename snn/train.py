"""Train one policy on one task (ARS V2-t by default) under the paper's protocol, with an
evaluation curve, a checkpoint after every iteration and exact resumption.

Protocol (Wang et al. 2024, Section 4.1; :class:`~snn.tasks.Protocol`): ``steps`` training
environment steps; an evaluation of ``eval_episodes`` noise-free episodes (the current theta,
the current normaliser, no reward shift) at step 0, whenever another ``eval_every`` steps have been
trained, and at the end. The final score is the last evaluation; the area under the curve (AUC)
is the trapezoid integral of the mean evaluation reward over training steps divided by the steps
covered (i.e. the curve's average reward). Evaluation episodes do not count towards the budget.

Determinism: everything random derives from ``seed`` and the iteration number (directions,
episode seeds) or from ``seed`` alone (evaluation seeds), so the same seed gives the same curve, and
a run resumed from a checkpoint equals the uninterrupted one bit for bit.
"""

from __future__ import annotations

import hashlib
import json
import time
import warnings
from dataclasses import asdict, dataclass, field
from pathlib import Path

import numpy as np


from topokit.validation import check_choice

from snn import checkpoint as ckpt
from snn.ars import ARS, episode_seeds
from snn.hillclimb import HillClimb
from snn.normalize import ObsStats
from snn.parallel import Evaluator
from snn.errors import FewUpdatesWarning
from snn.tasks import WARN_UPDATES, ARSConfig, Protocol, get_task, updates_within

OPTIMIZERS = {"ars": ARS, "hillclimb": HillClimb}
ALGORITHM_VERSION = 2  # 2: compiled SNN kernel (snn.kernel). Bump when a change alters the numbers a configuration produces


@dataclass(frozen=True)
class TrainResult:
    """Learning curve and final state of one training run."""

    config: dict
    eval_steps: np.ndarray
    eval_mean: np.ndarray
    eval_std: np.ndarray
    train_steps: int
    iterations: int
    wall_s: float
    nan_episodes: int
    theta: np.ndarray = field(repr=False)
    obs_mean: np.ndarray = field(repr=False)
    obs_std: np.ndarray = field(repr=False)

    @property
    def final_mean(self) -> float:
        return float(self.eval_mean[-1])

    @property
    def final_std(self) -> float:
        return float(self.eval_std[-1])

    @property
    def auc(self) -> float:
        span = self.eval_steps[-1] - self.eval_steps[0]
        if span <= 0:
            return float(self.eval_mean[-1])
        return float(np.trapezoid(self.eval_mean, self.eval_steps) / span)

    @property
    def steps_per_s(self) -> float:
        return self.train_steps / self.wall_s if self.wall_s > 0 else float("nan")

    def to_frame(self):
        import pandas as pd

        return pd.DataFrame({"step": self.eval_steps, "eval_mean": self.eval_mean, "eval_std": self.eval_std})

    def to_dict(self) -> dict:
        out = {k: getattr(self, k) for k in ("config", "train_steps", "iterations", "wall_s", "nan_episodes")}
        for k in ("eval_steps", "eval_mean", "eval_std", "theta", "obs_mean", "obs_std"):
            out[k] = np.asarray(getattr(self, k)).tolist()
        return out

    @classmethod
    def from_dict(cls, data: dict) -> TrainResult:
        arrays = {k: np.asarray(data[k], np.int64 if k == "eval_steps" else np.float64)
                  for k in ("eval_steps", "eval_mean", "eval_std", "theta", "obs_mean", "obs_std")}
        return cls(config=data["config"], train_steps=int(data["train_steps"]), iterations=int(data["iterations"]),
                   wall_s=float(data["wall_s"]), nan_episodes=int(data["nan_episodes"]), **arrays)

    def plot(self, ax=None, label=None):
        import matplotlib.pyplot as plt

        ax = ax or plt.subplots(figsize=(5, 3))[1]
        ax.plot(self.eval_steps, self.eval_mean, label=label)
        ax.fill_between(self.eval_steps, self.eval_mean - self.eval_std, self.eval_mean + self.eval_std, alpha=0.2)
        ax.set_xlabel("training steps")
        ax.set_ylabel("evaluation reward")
        return ax


def run_config(policy, task, seed, protocol: Protocol, ars: ARSConfig, optimizer: str) -> dict:
    """The full configuration of a run (what its cache hash covers)."""
    return {"policy": policy.config(), "task": task.name, "seed": int(seed), "protocol": asdict(protocol),
            "ars": asdict(ars), "optimizer": optimizer, "version": ALGORITHM_VERSION}


def config_hash(config: dict) -> str:
    return hashlib.sha256(json.dumps(config, sort_keys=True).encode()).hexdigest()[:20]


def train(policy, task, *, seed: int = 0, protocol: Protocol = Protocol(), ars: ARSConfig | None = None,
          optimizer: str = "ars", workers: int = 1, backend: str = "local", checkpoint=None,
          progress: bool = True, evaluator: Evaluator | None = None, env_factory=None,
          stop_after: int | None = None, on_eval=None) -> TrainResult:
    """Train ``policy`` on ``task``; see the module docstring for the protocol.

    ``ars`` defaults to the task's :class:`~snn.tasks.ARSConfig`. ``checkpoint`` (a path) is written
    after every iteration and, if it exists, resumed from. ``stop_after`` stops after that many
    iterations of this call (for tests of resumption; the result then covers a partial run).
    ``on_eval(steps, mean, std)`` is called after every evaluation (e.g. to report a learning curve to
    a tuner, which may stop the run by raising); it does not change the numbers.
    """
    task = get_task(task)
    ars = ars or task.ars_for(policy.config().get("kind"))
    max_steps = min(protocol.max_episode_steps, task.max_episode_steps)
    n_updates = updates_within(ars, protocol.steps, max_steps)
    if n_updates < WARN_UPDATES:
        warnings.warn(FewUpdatesWarning(
            f"{protocol.steps} steps allow only {n_updates:.1f} ARS updates on {task.name} (each takes up to 2N x "
            f"episode length = 2 x {ars.n_directions} x {max_steps} steps); it will barely learn: give more "
            f"steps or a smaller n_directions"), stacklevel=2)
    check_choice("optimizer", optimizer, OPTIMIZERS)
    opt = OPTIMIZERS[optimizer](ars, seed)
    config = run_config(policy, task, seed, protocol, ars, optimizer)
    chash = config_hash(config)
    eval_seeds = episode_seeds(seed, 2, 0, protocol.eval_episodes)

    theta, stats = policy.init_params(seed), ObsStats.empty(policy.obs_dim)
    it = steps = nan = 0
    wall = 0.0
    curve: list[tuple[int, float, float]] = []
    path = Path(checkpoint) if checkpoint is not None else None
    if path is not None and path.exists():
        state = ckpt.load(path, chash)
        theta = state["theta"]
        stats = ObsStats(float(state["obs_count"]), state["obs_mean"], state["obs_m2"])
        it, steps, nan, wall = int(state["iteration"]), int(state["steps"]), int(state["nan"]), float(state["wall_s"])
        curve = [tuple(row) for row in state["curve"].tolist()]
        opt.load_state(json.loads(str(state["optimizer"])))

    own = evaluator is None
    ev = evaluator or Evaluator(policy, task, workers=workers, backend=backend, env_factory=env_factory)
    bar = _progress(progress, protocol.steps, steps, f"{config['policy'].get('graph') or config['policy']['kind']} "
                    f"{task.name} seed {seed}")
    try:
        def evaluate():
            nonlocal nan
            batch = ev.run(np.repeat(theta[None], protocol.eval_episodes, 0), eval_seeds, stats.mean, stats.std,
                           max_steps=max_steps)
            nan += int(batch.nan.sum())
            curve.append((steps, float(batch.returns.mean()), float(batch.returns.std())))
            if on_eval is not None:
                on_eval(*curve[-1])

        start = time.perf_counter()
        if not curve:
            evaluate()
        done_here = 0
        while steps < protocol.steps and (stop_after is None or done_here < stop_after):
            params, seeds = opt.propose(theta, it)
            batch = ev.run(params, seeds, stats.mean, stats.std, max_steps=max_steps, reward_shift=ars.reward_shift)
            theta = opt.update(theta, batch.returns)
            stats = stats.merge(batch.lengths.sum(), batch.obs_sum.sum(axis=0), batch.obs_sumsq.sum(axis=0))
            new_steps = int(batch.lengths.sum())
            steps, it, done_here = steps + new_steps, it + 1, done_here + 1
            nan += int(batch.nan.sum())
            if steps // protocol.eval_every > curve[-1][0] // protocol.eval_every or steps >= protocol.steps:
                evaluate()
            bar.update(new_steps)
            bar.set_postfix(eval=f"{curve[-1][1]:.1f}", refresh=False)
            if path is not None:
                ckpt.save(path, {"config_hash": np.array(chash), "theta": theta, "obs_count": np.array(stats.count),
                                 "obs_mean": stats.mean, "obs_m2": stats.m2, "iteration": np.array(it),
                                 "steps": np.array(steps), "nan": np.array(nan),
                                 "wall_s": np.array(wall + time.perf_counter() - start),
                                 "curve": np.array(curve, np.float64).reshape(-1, 3),
                                 "optimizer": np.array(json.dumps(opt.state()))})
        wall += time.perf_counter() - start
    finally:
        bar.close()
        if own:
            ev.close()
    arr = np.array(curve, np.float64).reshape(-1, 3)
    return TrainResult(config=config, eval_steps=arr[:, 0].astype(np.int64), eval_mean=arr[:, 1], eval_std=arr[:, 2],
                       train_steps=steps, iterations=it, wall_s=wall, nan_episodes=nan, theta=theta,
                       obs_mean=stats.mean, obs_std=stats.std)


def _progress(enabled: bool, total: int, initial: int, desc: str):
    from tqdm.auto import tqdm

    return tqdm(total=total, initial=min(initial, total), desc=desc, unit="step", disable=not enabled, leave=False)
