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
from numbers import Integral
from pathlib import Path

import numpy as np

from topokit.validation import Boolean, InstanceOf, Interval, Options, validate_params

from snn import checkpoint as ckpt
from snn.ars import ARS, episode_seeds
from snn.errors import FewUpdatesWarning
from snn.evaluator import ROLLOUT_BACKENDS, Evaluator
from snn.hillclimb import HillClimb
from snn.normalize import ObsStats
from snn.policies.base import Policy
from snn.policies.baselines import LinearPolicy
from snn.tasks import WARN_UPDATES, ARSConfig, Protocol, get_task, updates_within

OPTIMIZERS = {"ars": ARS, "hillclimb": HillClimb}
ALGORITHM_VERSION = 2  # 2: compiled SNN kernel (snn.kernel). Bump when a change alters the numbers a configuration produces


@dataclass(frozen=True)
class TrainResult:
    """Learning curve and final state of one training run (frozen), as :func:`train` returns it.

    Parameters
    ----------
    config : dict
        The run's full configuration (policy, task, seed, protocol, ARS setting, optimizer,
        algorithm version): what its cache hash covers.
    eval_steps : numpy.ndarray
        ``(E,)`` int64 training steps at which the evaluations were made (0 first).
    eval_mean : numpy.ndarray
        ``(E,)`` mean return of each evaluation's noise-free episodes.
    eval_std : numpy.ndarray
        ``(E,)`` their std.
    train_steps : int
        Training environment steps played (evaluations not counted).
    iterations : int
        Optimiser updates made.
    wall_s : float
        Seconds spent (over all resumptions).
    nan_episodes : int
        Episodes that ended on a non-finite observation.
    theta : numpy.ndarray
        ``(P,)`` final parameters.
    obs_mean : numpy.ndarray
        ``(obs_dim,)`` final observation mean of the normaliser.
    obs_std : numpy.ndarray
        ``(obs_dim,)`` final observation std.

    Examples
    --------
    >>> from snn import LinearPolicy, Protocol, train
    >>> protocol = Protocol(steps=2000, eval_every=1000, eval_episodes=2, max_episode_steps=25)
    >>> result = train(LinearPolicy(2, 1), "MountainCarContinuous-v0", protocol=protocol, progress=False)
    >>> result.iterations, result.train_steps, result.eval_steps.tolist()
    (10, 2000, [0, 1000, 2000])
    >>> result.to_frame().columns.tolist()
    ['step', 'eval_mean', 'eval_std']
    >>> bool(result.final_mean == result.eval_mean[-1]), isinstance(result.auc, float)
    (True, True)
    """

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
        """Mean return of the last evaluation (the run's final score)."""
        return float(self.eval_mean[-1])

    @property
    def final_std(self) -> float:
        """Std of the last evaluation's returns."""
        return float(self.eval_std[-1])

    @property
    def auc(self) -> float:
        """Area under the learning curve per training step: the curve's average reward.

        The trapezoid integral of ``eval_mean`` over ``eval_steps`` divided by the steps covered
        (the final mean when the curve has a single point).
        """
        span = self.eval_steps[-1] - self.eval_steps[0]
        if span <= 0:
            return float(self.eval_mean[-1])
        return float(np.trapezoid(self.eval_mean, self.eval_steps) / span)

    @property
    def steps_per_s(self) -> float:
        """Training environment steps per wall-clock second (NaN for a run that took no time)."""
        return self.train_steps / self.wall_s if self.wall_s > 0 else float("nan")

    def to_frame(self):
        """Return the learning curve as a table.

        Returns
        -------
        pandas.DataFrame
            One row per evaluation: ``step``, ``eval_mean``, ``eval_std``.
        """
        import pandas as pd

        return pd.DataFrame({"step": self.eval_steps, "eval_mean": self.eval_mean, "eval_std": self.eval_std})

    def to_dict(self) -> dict:
        """Return the result as plain JSON-able data (lists for the arrays).

        Returns
        -------
        dict
            Every field; :meth:`from_dict` reads it back exactly.
        """
        out = {k: getattr(self, k) for k in ("config", "train_steps", "iterations", "wall_s", "nan_episodes")}
        for k in ("eval_steps", "eval_mean", "eval_std", "theta", "obs_mean", "obs_std"):
            out[k] = np.asarray(getattr(self, k)).tolist()
        return out

    @classmethod
    def from_dict(cls, data: dict) -> TrainResult:
        """Read a result back from :meth:`to_dict`'s data.

        Parameters
        ----------
        data : dict
            What :meth:`to_dict` returned (e.g. after a JSON round trip).

        Returns
        -------
        TrainResult
            The result, arrays as int64 (``eval_steps``) and float64.
        """
        arrays = {k: np.asarray(data[k], np.int64 if k == "eval_steps" else np.float64)
                  for k in ("eval_steps", "eval_mean", "eval_std", "theta", "obs_mean", "obs_std")}
        return cls(config=data["config"], train_steps=int(data["train_steps"]), iterations=int(data["iterations"]),
                   wall_s=float(data["wall_s"]), nan_episodes=int(data["nan_episodes"]), **arrays)

    def plot(self, ax=None, label=None):
        """Plot the learning curve: mean evaluation reward with a +-std band.

        Parameters
        ----------
        ax : matplotlib.axes.Axes, optional
            Where to draw. Default: a new 5 x 3 in figure.
        label : str, optional
            Legend label of the curve.

        Returns
        -------
        matplotlib.axes.Axes
            The axes drawn on.
        """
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


@validate_params(policy=InstanceOf(Policy, "a Policy (e.g. SNNPolicy.from_graph(layered, obs_dim, act_dim))",
                                   example=lambda: LinearPolicy(2, 1)),
                 seed=Interval(Integral, 0), protocol=InstanceOf(Protocol, "a Protocol", example=Protocol),
                 ars=InstanceOf(ARSConfig, "an ARSConfig", none_ok=True), optimizer=Options(OPTIMIZERS, "optimizer"),
                 workers=Interval(Integral, 1), backend=Options(ROLLOUT_BACKENDS, "rollout backend"),
                 progress=Boolean(), stop_after=Interval(Integral, 1, none_ok=True))
def train(policy, task, *, seed: int = 0, protocol: Protocol = Protocol(), ars: ARSConfig | None = None,
          optimizer: str = "ars", workers: int = 1, backend: str = "processes", checkpoint=None,
          progress: bool = True, evaluator: Evaluator | None = None, env_factory=None,
          stop_after: int | None = None, on_eval=None) -> TrainResult:
    """Train a policy on a task with ARS V2-t (or the hill-climber) under the paper's protocol.

    ``protocol.steps`` training steps; an evaluation of ``eval_episodes`` noise-free episodes (the
    current parameters and normaliser, no reward shift) at step 0, whenever another ``eval_every``
    steps have been trained, and at the end. Everything random derives from ``seed``, so the same
    seed gives the same curve, and a run resumed from its checkpoint equals the uninterrupted one
    bit for bit.

    Parameters
    ----------
    policy : Policy
        The policy (e.g. :class:`SNNPolicy`), sized for the task.
    task : Task or str
        The task.
    seed : int, default 0
        Seed of the initial parameters, the directions, and the training and evaluation episodes.
    protocol : Protocol, default Protocol()
        Budget and evaluation schedule (the paper's: 300k steps, 10 episodes every 10k).
    ars : ARSConfig, optional
        ARS setting. Default: the task's default for the policy's family (:meth:`Task.ars_for`).
    optimizer : {'ars', 'hillclimb'}, default 'ars'
        :class:`~snn.ars.ARS` or the authors' :class:`~snn.hillclimb.HillClimb`.
    workers : int, default 1
        Rollout workers (processes when > 1).
    backend : {'processes', 'ray'}, default 'processes'
        Where rollouts run (:class:`Evaluator`).
    checkpoint : str or os.PathLike, optional
        A checkpoint file, written atomically after every iteration and, if it exists, resumed from.
    progress : bool, default True
        Show a progress bar.
    evaluator : Evaluator, optional
        Reuse this evaluator (not closed here) instead of making one from ``workers``/``backend``.
    env_factory : callable, optional
        ``env_factory() -> gymnasium.Env`` replacing ``task.make``.
    stop_after : int, optional
        Stop after that many iterations of this call (the result then covers a partial run; used
        to test resumption).
    on_eval : callable, optional
        ``on_eval(steps, mean, std)`` after every evaluation (e.g. to report to a tuner, which may
        stop the run by raising); it does not change the numbers.

    Returns
    -------
    TrainResult
        The learning curve, final parameters and normaliser.

    Raises
    ------
    topokit.errors.UnknownNameError
        An unknown task, optimizer or backend.
    snn.errors.CheckpointError
        A checkpoint that is damaged or belongs to another configuration.
    snn.errors.SpecMismatchError
        A policy that does not fit the task.

    Warns
    -----
    snn.errors.FewUpdatesWarning
        A budget that allows fewer than 10 ARS updates (each takes up to 2N episodes).

    See Also
    --------
    score : Train many topologies and seeds, cached and resumable.

    References
    ----------
    .. [1] Wang, Y. et al. (2024). Brain topology improved spiking neural network for efficient
       reinforcement learning of continuous control. Front. Neurosci. 18:1325062, Section 4.1.
       https://doi.org/10.3389/fnins.2024.1325062
    .. [2] Mania, H., Guy, A. & Recht, B. (2018). Simple random search provides a competitive
       approach to reinforcement learning. arXiv:1803.07055 (NeurIPS 2018).

    Examples
    --------
    Train a 5-neuron spiking network (:func:`topokit.examples.small_layered <topokit.small_layered>`)
    on MountainCar for 2,000 steps (ten ARS updates of 2 x 4 episodes of at most 25 steps), then
    resume a run from its checkpoint:

    >>> import os, tempfile
    >>> from snn import Protocol, SNNPolicy, train
    >>> from topokit.examples import small_layered
    >>> checkpoint = os.path.join(tempfile.mkdtemp(), "run.ckpt.npz")
    >>> policy = SNNPolicy.from_graph(small_layered(), 2, 1)
    >>> protocol = Protocol(steps=2000, eval_every=1000, eval_episodes=2, max_episode_steps=25)
    >>> result = train(policy, "MountainCarContinuous-v0", protocol=protocol, seed=1, progress=False)
    >>> result.iterations, result.train_steps, result.eval_steps.tolist(), result.theta.shape
    (10, 2000, [0, 1000, 2000], (12,))
    >>> part = train(policy, "MountainCarContinuous-v0", protocol=protocol, seed=1, progress=False,
    ...              checkpoint=checkpoint, stop_after=4)
    >>> resumed = train(policy, "MountainCarContinuous-v0", protocol=protocol, seed=1, progress=False,
    ...                 checkpoint=checkpoint)
    >>> part.iterations, resumed.iterations, bool((resumed.theta == result.theta).all())
    (4, 10, True)
    """
    task = get_task(task)
    if ars is None:
        task.warn_if_untuned(policy.config().get("kind"))
    ars = ars or task.ars_for(policy.config().get("kind"))
    max_steps = min(protocol.max_episode_steps, task.max_episode_steps)
    n_updates = updates_within(ars, protocol.steps, max_steps)
    if n_updates < WARN_UPDATES:
        warnings.warn(FewUpdatesWarning(
            f"{protocol.steps} steps allow only {n_updates:.1f} ARS updates on {task.name} if its episodes run to "
            f"their limit (each update takes up to 2N x episode length = 2 x {ars.n_directions} x {max_steps} steps); "
            f"then it will barely learn: give more steps or a smaller n_directions"), stacklevel=2)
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
