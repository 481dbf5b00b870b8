"""The paper's other learning rules: PPO (MLP policy) and recurrent PPO (LSTM policy) from
stable-baselines3 / sb3-contrib (optional extra ``brain-topokit[baselines]``), trained under the
same protocol as ARS (:class:`~snn.tasks.Protocol`: budget, evaluation schedule, evaluation seeds,
episode limit) so their curves sit in the same score table. Hyperparameters: rl-baselines3-zoo's
tuned ones for the task (:data:`ZOO_HYPERPARAMETERS`, with its observation and reward
normalisation; every task of the paper has an entry), else SB3's defaults; a caller's ``options``
override both. Torch on
the CPU with one thread. RecurrentPPO runs sb3-contrib's LSTM policy with its gradient passes over
whole sequences (:class:`snn.recurrent_policy.SequenceLstmPolicy`: the same equations, faster). Finished runs
are cached by :func:`snn.scoring.score` like ARS runs, and an interrupted run resumes from its checkpoint
after its last evaluation (:mod:`snn.sb3_state`), bit for bit.
"""

from __future__ import annotations

import time
from pathlib import Path

import numpy as np

from topokit.errors import ConstraintError, UnknownNameError
from topokit.validation import check_choice

from snn import checkpoint as ckpt
from snn import sb3_state
from snn.ars import episode_seeds
from snn.tasks import Protocol, Task, get_task
from snn.training import ALGORITHM_VERSION, TrainResult, config_hash

SB3_BASELINES = ("ppo", "recurrent-ppo")


def _tuned(batch_size, n_steps, gamma, learning_rate, ent_coef, clip_range, n_epochs, gae_lambda, max_grad_norm,
           vf_coef) -> dict:
    """One of the zoo's tuned MuJoCo entries (its ``# Tuned`` block: two 256-unit ReLU layers each for
    the policy and the value function, log std -2, normalisation)."""
    return {"normalize": True, "batch_size": batch_size, "n_steps": n_steps, "gamma": gamma,
            "learning_rate": learning_rate, "ent_coef": ent_coef, "clip_range": clip_range, "n_epochs": n_epochs,
            "gae_lambda": gae_lambda, "max_grad_norm": max_grad_norm, "vf_coef": vf_coef,
            "policy_kwargs": {"log_std_init": -2, "ortho_init": False, "activation_fn": "relu",
                              "net_arch": {"pi": [256, 256], "vf": [256, 256]}}}


# rl-baselines3-zoo's tuned MuJoCo entries, the same in hyperparams/ppo.yml and ppo_lstm.yml (the zoo's
# HumanoidStandup entry is for -v2, whose model -v4 keeps)
_MUJOCO = {
    "HalfCheetah": _tuned(64, 512, 0.98, 2.0633e-05, 0.000401762, 0.1, 20, 0.92, 0.8, 0.58096),
    "Humanoid": _tuned(256, 512, 0.95, 3.56987e-05, 0.00238306, 0.3, 5, 0.9, 2, 0.431892),
    "HumanoidStandup": _tuned(32, 512, 0.99, 2.55673e-05, 3.62109e-06, 0.3, 20, 0.9, 0.7, 0.430793),
}
#: rl-baselines3-zoo's tuned hyperparameters (github.com/DLR-RM/rl-baselines3-zoo, hyperparams/ppo.yml and
#: ppo_lstm.yml at commit 22e3ff2) for (kind, task): MountainCarContinuous-v0 (for recurrent-ppo the zoo's
#: only MountainCar entry, MountainCarContinuousNoVel-v0, with its 32-unit LSTMs) and the tuned MuJoCo
#: entries for HalfCheetah, Humanoid and HumanoidStandup (-v4 and -v5). ``normalize``: VecNormalize of
#: observations and rewards during training, its observation statistics applied in evaluation. The zoo's
#: ``n_envs`` (8 for recurrent MountainCar) is not taken: every run steps one environment, as ARS counts steps.
ZOO_HYPERPARAMETERS = {
    ("ppo", "MountainCarContinuous-v0"): {
        "normalize": True, "batch_size": 256, "n_steps": 8, "gamma": 0.9999, "learning_rate": 7.77e-05,
        "ent_coef": 0.00429, "clip_range": 0.1, "n_epochs": 10, "gae_lambda": 0.9, "max_grad_norm": 5,
        "vf_coef": 0.19, "use_sde": True, "policy_kwargs": {"log_std_init": -3.29, "ortho_init": False}},
    ("recurrent-ppo", "MountainCarContinuous-v0"): {
        "normalize": True, "batch_size": 256, "n_steps": 1024, "gamma": 0.9999, "learning_rate": 7.77e-05,
        "ent_coef": 0.00429, "clip_range": 0.1, "n_epochs": 10, "gae_lambda": 0.9, "max_grad_norm": 5,
        "vf_coef": 0.19, "use_sde": True, "sde_sample_freq": 8,
        "policy_kwargs": {"log_std_init": 0.0, "ortho_init": False, "lstm_hidden_size": 32, "enable_critic_lstm": True,
                          "net_arch": {"pi": [64], "vf": [64]}}},
    **{(kind, f"{task}-v{v}"): entry for task, entry in _MUJOCO.items() for v in (4, 5)
       for kind in SB3_BASELINES},
}


def sb3_options(kind: str, task: Task, options: dict | None = None) -> dict:
    """The hyperparameters a run of ``kind`` on ``task`` uses: the zoo's (:data:`ZOO_HYPERPARAMETERS`), then ``options``."""
    return {**ZOO_HYPERPARAMETERS.get((kind, task.name), {}), **(options or {})}


def _algorithm(kind: str):
    """The SB3 class of ``kind``, or a ConstraintError saying how to install the extra."""
    check_choice("SB3 baseline", kind, SB3_BASELINES)
    try:
        if kind == "ppo":
            from stable_baselines3 import PPO

            return PPO
        from sb3_contrib import RecurrentPPO

        return RecurrentPPO
    except ImportError as exc:  # pragma: no cover - depends on the environment
        raise ConstraintError("PPO baselines need stable-baselines3 and sb3-contrib: "
                              "pip install 'brain-topokit[baselines]' (CPU torch suffices)") from exc


def sb3_parameters(kind: str) -> tuple[str, ...]:
    """The options a run of ``kind`` takes: its SB3 constructor's keywords (``learning_rate``, ``n_steps``,
    ``policy_kwargs``, ...; not those :func:`train_sb3` sets itself) and ``normalize``."""
    import inspect

    own = {"self", "policy", "env", "seed", "verbose", "device", "tensorboard_log", "_init_setup_model"}
    return tuple(p for p in inspect.signature(_algorithm(kind).__init__).parameters if p not in own) + ("normalize",)


def sb3_config(kind: str, task: Task, seed: int, protocol: Protocol, options: dict | None = None) -> dict:
    from dataclasses import asdict

    policy = {"kind": kind, "options": dict(sorted(sb3_options(kind, task, options).items()))}
    if kind == "recurrent-ppo":  # sb3-contrib's policy with whole-sequence LSTM passes (same equations, other rounding)
        policy["policy_class"] = "snn.recurrent_policy.SequenceLstmPolicy"
    return {"policy": policy, "task": task.name, "seed": int(seed), "protocol": asdict(protocol), "optimizer": kind,
            "version": ALGORITHM_VERSION}


def _torch_on_one_thread():
    """torch, set to one CPU thread: every SB3 run here is a single-threaded job (two jobs share two cores)."""
    import torch

    torch.set_num_threads(1)
    return torch


def build_model(kind: str, env, seed: int, options: dict, policy=None):
    """The SB3 model of ``kind`` on ``env`` with ``options`` (the zoo's activation names made torch classes),
    torch on the CPU with one thread; ``policy`` defaults to ``MlpPolicy`` for PPO and
    :class:`~snn.recurrent_policy.SequenceLstmPolicy` for RecurrentPPO."""
    algorithm = _algorithm(kind)
    torch = _torch_on_one_thread()
    options = dict(options)
    if "policy_kwargs" in options:  # the zoo names activation functions; torch wants the class
        kwargs = dict(options["policy_kwargs"])
        if isinstance(kwargs.get("activation_fn"), str):
            kwargs["activation_fn"] = {"relu": torch.nn.ReLU, "tanh": torch.nn.Tanh}[kwargs["activation_fn"]]
        options["policy_kwargs"] = kwargs
    if policy is None and kind == "ppo":
        policy = "MlpPolicy"
    elif policy is None:
        from snn.recurrent_policy import SequenceLstmPolicy

        policy = SequenceLstmPolicy
    return algorithm(policy, env, seed=seed, verbose=0, device="cpu", **options)


def _evaluate(model, task: Task, seeds, max_steps: int, normalizer=None) -> np.ndarray:
    returns = []
    for s in seeds:
        env = task.make()
        obs, _ = env.reset(seed=int(s))
        state, start, total = None, np.ones((1,), bool), 0.0
        for _ in range(max_steps):
            seen = obs[None] if normalizer is None else normalizer.normalize_obs(obs[None])
            action, state = model.predict(seen, state=state, episode_start=start, deterministic=True)
            start = np.zeros((1,), bool)
            obs, reward, term, trunc, _ = env.step(action[0])
            total += float(reward)
            if term or trunc or not np.all(np.isfinite(obs)):
                break
        env.close()
        returns.append(total)
    return np.asarray(returns)


def train_sb3(kind: str, task, *, seed: int = 0, protocol: Protocol = Protocol(), options: dict | None = None,
              on_eval=None, checkpoint=None) -> TrainResult:
    """Train PPO or recurrent PPO (stable-baselines3) under the ARS protocol and evaluate it alike.

    The paper's other learning rules. Training runs in chunks of ``eval_every`` steps (rounded up
    to SB3's rollout length ``n_steps``), each followed by an evaluation of ``eval_episodes``
    deterministic episodes with the same seeds as ARS runs, so the curve fits in the same
    :class:`~snn.scoring.ScoreTable`. rl-baselines3-zoo's hyperparameters for the task
    (:data:`ZOO_HYPERPARAMETERS`), torch on the CPU with one thread. Needs the optional extra ``brain-topokit[baselines]``.

    Parameters
    ----------
    kind : {'ppo', 'recurrent-ppo'}
        PPO with an MLP policy, or sb3-contrib's RecurrentPPO with an LSTM policy.
    task : Task or str
        The task.
    seed : int, default 0
        Seed of SB3 and of the evaluation episodes.
    protocol : Protocol, default Protocol()
        Budget, evaluation schedule and episode limit (the paper's by default).
    options : dict, optional
        Keywords of the SB3 constructor (e.g. ``n_steps``, ``batch_size``, ``learning_rate``) and
        ``normalize`` (bool), over the zoo's hyperparameters for the task (:func:`sb3_parameters`).
    on_eval : callable, optional
        ``on_eval(steps, mean, std)`` after every evaluation (e.g. to report to a tuner, which may
        stop the run by raising).
    checkpoint : str or os.PathLike, optional
        A checkpoint file, written atomically after every evaluation and, if it exists, resumed
        from: the resumed run equals the uninterrupted one bit for bit (:mod:`snn.sb3_state`).

    Returns
    -------
    TrainResult
        The learning curve; ``theta`` holds the policy network's parameters flattened,
        ``iterations`` the number of training chunks.

    Raises
    ------
    topokit.errors.UnknownNameError
        An unknown ``kind``, task or option.
    topokit.errors.ConstraintError
        stable-baselines3 or sb3-contrib is not installed (``pip install 'brain-topokit[baselines]'``).
    snn.errors.CheckpointError
        A checkpoint that is damaged or belongs to another configuration.

    References
    ----------
    .. [1] Schulman, J., Wolski, F., Dhariwal, P., Radford, A. & Klimov, O. (2017). Proximal policy
       optimization algorithms. arXiv:1707.06347.
    .. [2] Raffin, A. et al. (2021). Stable-Baselines3: reliable reinforcement learning
       implementations. J. Mach. Learn. Res. 22(268), 1-8.
    .. [3] Wang, Y. et al. (2024). Brain topology improved spiking neural network for efficient
       reinforcement learning of continuous control. Front. Neurosci. 18:1325062.
       https://doi.org/10.3389/fnins.2024.1325062
    .. [4] Raffin, A. (2020). RL Baselines3 Zoo. https://github.com/DLR-RM/rl-baselines3-zoo

    Examples
    --------
    With the extra installed, a short PPO run on MountainCar is
    ``train_sb3("ppo", "MountainCarContinuous-v0", protocol=Protocol(steps=64, eval_every=64,
    eval_episodes=1, max_episode_steps=20), options={"n_steps": 64, "batch_size": 32})`` (its
    evaluations are at steps 0 and 64). The kinds, and what an unknown one says:

    >>> from snn import SB3_BASELINES, train_sb3
    >>> SB3_BASELINES
    ('ppo', 'recurrent-ppo')
    >>> train_sb3("a2c", "MountainCarContinuous-v0")
    Traceback (most recent call last):
    ...
    topokit.errors.UnknownNameError: unknown SB3 baseline 'a2c' (2 SB3 baselines are known)
    """
    check_choice("SB3 baseline", kind, SB3_BASELINES)
    import gymnasium as gym

    task = get_task(task)
    given = options
    known = sb3_parameters(kind)
    for name in options or {}:
        if name not in known:
            raise UnknownNameError("SB3 option", name, known)
    max_steps = min(protocol.max_episode_steps, task.max_episode_steps)
    env = gym.wrappers.TimeLimit(task.make(), max_steps)
    options = sb3_options(kind, task, options)
    normalizer = None
    if options.pop("normalize", False):
        from stable_baselines3.common.vec_env import DummyVecEnv, VecNormalize

        env = normalizer = VecNormalize(DummyVecEnv([lambda: env]), gamma=options.get("gamma", 0.99))
    config = sb3_config(kind, task, seed, protocol, given)
    chash, path = config_hash(config), Path(checkpoint) if checkpoint is not None else None
    eval_seeds = episode_seeds(seed, 2, 0, protocol.eval_episodes)
    curve, wall = [], 0.0
    if path is not None and path.exists():  # resume: the checkpoint's model, not a fresh one
        _torch_on_one_thread()
        state = ckpt.load(path, chash)
        model = sb3_state.restore(_algorithm(kind), env, state)
        curve, wall = [tuple(row) for row in state["curve"].tolist()], float(state["wall_s"])
    else:
        model = build_model(kind, env, seed, options)
    start = time.perf_counter()

    def evaluate():
        r = _evaluate(model, task, eval_seeds, max_steps, normalizer)
        curve.append((model.num_timesteps, r.mean(), r.std()))
        if on_eval is not None:
            on_eval(*curve[-1])
        if path is not None:
            ckpt.save(path, {"config_hash": np.array(chash), "curve": np.array(curve, np.float64),
                             "wall_s": np.array(wall + time.perf_counter() - start), **sb3_state.capture(model)})

    try:
        if not curve:
            evaluate()
        while model.num_timesteps < protocol.steps:
            model.learn(total_timesteps=min(protocol.eval_every, protocol.steps - model.num_timesteps),
                        reset_num_timesteps=False)
            evaluate()
    finally:
        env.close()
    arr = np.array(curve, np.float64)
    theta = np.concatenate([p.detach().cpu().numpy().ravel() for p in model.policy.parameters()])
    dim = env.observation_space.shape[0]
    obs_mean, obs_std = np.zeros(dim), np.ones(dim)
    if normalizer is not None:
        obs_mean, obs_std = normalizer.obs_rms.mean, np.sqrt(normalizer.obs_rms.var + normalizer.epsilon)
    return TrainResult(config=config, eval_steps=arr[:, 0].astype(np.int64), eval_mean=arr[:, 1],
                       eval_std=arr[:, 2], train_steps=int(model.num_timesteps), iterations=len(curve) - 1,
                       wall_s=wall + time.perf_counter() - start, nan_episodes=0,
                       theta=theta.astype(np.float64), obs_mean=np.asarray(obs_mean, np.float64),
                       obs_std=np.asarray(obs_std, np.float64))
