"""The resumable state of a stable-baselines3 run, as named arrays for :mod:`snn.checkpoint`.

What a PPO or RecurrentPPO run carries from one training chunk to the next, so that a run resumed
from it equals the uninterrupted one bit for bit:

- the model as SB3 saves it (hyperparameters, counters, the last observation, the policy's and the
  optimiser's parameters) and, for RecurrentPPO, the LSTM states of the episode under way;
- :class:`~stable_baselines3.common.vec_env.VecNormalize`'s running statistics and discounted returns;
- the environment in mid-episode: every wrapper's scalar attributes (e.g. ``TimeLimit``'s step
  count), the unwrapped environment's arrays and random generator and, for a MuJoCo task, its whole
  ``MjData``;
- the random generators SB3 draws from (torch's, numpy's and Python's global ones).

Without ``VecNormalize`` SB3 adds a ``Monitor``; its per-episode sums, read only by SB3's logging,
start afresh on resumption.

The model and the ``MjData`` travel as their own pickles (SB3's zip file and mujoco's pickling), so a
checkpoint is trusted local data, like SB3's saved models: :mod:`snn.checkpoint`'s checksum guards it
against damage, not against tampering.
"""

from __future__ import annotations

import io
import json
import pickle
import random

import numpy as np

_SCALARS = (bool, int, float, type(None))


def capture(model) -> dict:
    """Return the state of ``model`` and of the environment it trains on (its one-environment
    ``DummyVecEnv``, possibly inside a ``VecNormalize``) as named arrays."""
    import torch

    buffer = io.BytesIO()
    model.save(buffer)
    arrays = {"sb3_model": np.frombuffer(buffer.getvalue(), np.uint8),
              "rng_torch": torch.get_rng_state().numpy(),
              "rng_numpy": np.asarray(np.random.get_state()[1]),
              "rng_numpy_rest": np.array(json.dumps(np.random.get_state()[2:])),
              "rng_python": np.array(json.dumps(random.getstate()))}
    for i, tensor in enumerate(_lstm_tensors(model)):
        arrays[f"lstm_{i}"] = tensor.numpy().copy()
    venv = model.get_env()
    if hasattr(venv, "obs_rms"):  # VecNormalize
        arrays.update(norm_obs_mean=venv.obs_rms.mean, norm_obs_var=venv.obs_rms.var,
                      norm_obs_count=np.float64(venv.obs_rms.count), norm_ret_mean=venv.ret_rms.mean,
                      norm_ret_var=venv.ret_rms.var, norm_ret_count=np.float64(venv.ret_rms.count),
                      norm_returns=venv.returns)
        venv = venv.venv
    arrays.update(_capture_env(venv.envs[0]))
    return arrays


def restore(algorithm, env, arrays: dict):
    """Return the model of ``algorithm`` (the SB3 class) captured in ``arrays`` (by :func:`capture`),
    training on ``env``, which is built as the captured model's was and is put into its captured state."""
    import torch

    # force_reset=False keeps the captured last observation: training goes on in the same episode
    model = algorithm.load(io.BytesIO(arrays["sb3_model"].tobytes()), env=env, device="cpu", force_reset=False)
    venv = model.get_env()
    if hasattr(venv, "obs_rms"):
        venv.obs_rms.mean, venv.obs_rms.var = arrays["norm_obs_mean"].copy(), arrays["norm_obs_var"].copy()
        venv.obs_rms.count = float(arrays["norm_obs_count"])
        venv.ret_rms.mean, venv.ret_rms.var = arrays["norm_ret_mean"].copy(), arrays["norm_ret_var"].copy()
        venv.ret_rms.count = float(arrays["norm_ret_count"])
        venv.returns = arrays["norm_returns"].copy()
        venv = venv.venv
    _restore_env(venv.envs[0], arrays)
    for i, tensor in enumerate(_lstm_tensors(model)):
        tensor.copy_(torch.from_numpy(arrays[f"lstm_{i}"]))
    # last: building the model drew from (and re-seeded) the global generators
    torch.set_rng_state(torch.from_numpy(arrays["rng_torch"].copy()))
    np.random.set_state(("MT19937", arrays["rng_numpy"].astype(np.uint32), *json.loads(str(arrays["rng_numpy_rest"]))))
    random.setstate(_tuples(json.loads(str(arrays["rng_python"]))))
    return model


def _lstm_tensors(model) -> list:
    states = getattr(model, "_last_lstm_states", None)
    if states is None:
        return []
    return [t for pair in (states.pi, states.vf) for t in pair]


def _layers(env):
    while True:
        yield env
        if not hasattr(env, "env"):
            return
        env = env.env


def _capture_env(env) -> dict:
    scalars = [{k: v for k, v in vars(layer).items() if isinstance(v, _SCALARS)} for layer in _layers(env)]
    base = env.unwrapped
    arrays = {"env_scalars": np.array(json.dumps(scalars)),
              "env_rng": np.array(json.dumps(base.np_random.bit_generator.state))}
    for name, value in vars(base).items():
        if isinstance(value, np.ndarray):
            arrays[f"env_array_{name}"] = value
    if _mujoco_data(base) is not None:
        arrays["env_mjdata"] = np.frombuffer(pickle.dumps(base.data), np.uint8)
    return arrays


def _restore_env(env, arrays: dict) -> None:
    for layer, scalars in zip(_layers(env), json.loads(str(arrays["env_scalars"]))):
        vars(layer).update(scalars)
    base = env.unwrapped
    base.np_random.bit_generator.state = json.loads(str(arrays["env_rng"]))
    for key, value in arrays.items():
        if key.startswith("env_array_"):
            setattr(base, key[len("env_array_"):], value.copy())
    if _mujoco_data(base) is not None:
        import mujoco

        mujoco.mj_copyData(base.data, base.model, pickle.loads(arrays["env_mjdata"].tobytes()))


def _mujoco_data(env):
    data = getattr(env, "data", None)
    return data if type(data).__name__ == "MjData" else None


def _tuples(value):
    """JSON's lists back into the tuples of :func:`random.getstate`."""
    return tuple(_tuples(v) for v in value) if isinstance(value, list) else value
