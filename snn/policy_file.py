"""A policy file: one trained network, self-describing, checksummed (``snn.save_policy`` / ``snn.load_policy``).

The file is a compressed NumPy archive (``.npz``; ``numpy.load`` or any zip reader opens it) of:

- ``meta``: a JSON document: the format (``"topokit-policy"``, format version), the task, the training
  seed, the run's full configuration (``config`` of :class:`snn.TrainResult`: the policy's
  ``config()``, protocol, ARS setting, optimizer), the policy's constructor options, the final
  evaluation curve, and the versions (:data:`snn.training.ALGORITHM_VERSION`, topokit, numpy,
  gymnasium, mujoco);
- ``theta`` (float64): every parameter; ``obs_mean`` / ``obs_std`` (float64): the observation normaliser
  (the policy sees ``(o - obs_mean) / obs_std``; actions are the policy's ``[-1, 1]`` output mapped onto
  the task's action box, :func:`snn.encoding.to_action_space`);
- for a spiking network, ``graph`` (the :class:`topokit.LayeredGraph`'s JSON, exact) and the network's
  neuron and synapse constants as they are simulated, float32 as in :class:`snn.Network` (per synapse:
  ``weights`` after normalisation, ``reversal``, ``sigma``, ``mu`` after gate centring; per neuron: ``cm``,
  ``gleak``, ``vleak``, ``threshold`` (inf for leaky integrators), ``reset``) and the readout calibration,
  so nothing is recomputed on loading;
- ``_sha256``: the SHA-256 over every other member (name, dtype, shape, bytes).

Why ``.npz`` and not checksummed JSON: the network's constants are float32 and the thresholds of
leaky integrators are infinite, which JSON cannot hold without conventions; an archive keeps every
array bit for bit with its dtype, compresses, and follows the pattern of the training checkpoints
(:mod:`snn.checkpoint`). The metadata stays readable JSON inside it.

:func:`load_policy` refuses (:class:`snn.errors.PolicyFileError`) a file that cannot be read
(truncated), fails its checksum (edited or damaged), is not a policy file, or was written by another
algorithm version (its numbers would not be reproduced). Spiking networks and the ARS baselines
(linear, MLP, LSTM) are saved; SB3 baselines are refused (their weights live in SB3's own files).
"""

from __future__ import annotations

import json
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from snn.checkpoint import READ_ERRORS, read_npz, write_npz
from snn.errors import PolicyFileError

FORMAT = "topokit-policy"
FORMAT_VERSION = 1
NETWORK_ARRAYS = ("weights", "reversal", "sigma", "mu", "cm", "gleak", "vleak", "threshold", "reset")
_EXAMPLE = "trained = snn.train(policy, task, ...); snn.save_policy(trained, 'run/policy.npz', policy=policy)"


@dataclass(frozen=True)
class TrainedPolicy:
    """One trained network, as :func:`load_policy` returns it (and :func:`save_policy` takes it).

    Parameters
    ----------
    policy : Policy
        The policy (:class:`snn.SNNPolicy`, or a linear / MLP / LSTM baseline), rebuilt exactly.
    theta : numpy.ndarray
        ``(P,)`` float64 parameters.
    obs_mean : numpy.ndarray
        ``(obs_dim,)`` float64 observation mean of the normaliser.
    obs_std : numpy.ndarray
        ``(obs_dim,)`` float64 observation std.
    task : str
        The task it was trained on.
    seed : int
        The training seed (the evaluation episodes' seeds derive from it).
    config : dict
        The run's full configuration (``config`` of :class:`snn.TrainResult`).
    eval_steps, eval_mean, eval_std : numpy.ndarray
        The evaluation curve of training (empty when not known).
    versions : dict
        The versions that wrote it (algorithm, file format, topokit, numpy, gymnasium, mujoco).

    Examples
    --------
    A policy with its parameters and normaliser, saved and read back:

    >>> import os, tempfile
    >>> import numpy as np
    >>> from snn import LinearPolicy, TrainedPolicy, load_policy, save_policy
    >>> trained = TrainedPolicy(LinearPolicy(2, 1), np.array([0.0, 10.0]), np.zeros(2), np.ones(2),
    ...                         "MountainCarContinuous-v0", seed=3)
    >>> back = load_policy(save_policy(trained, os.path.join(tempfile.mkdtemp(), "policy.npz")))
    >>> back.task, back.seed, back.theta.tolist(), back.policy.config()["kind"]
    ('MountainCarContinuous-v0', 3, [0.0, 10.0], 'linear')
    """

    policy: object
    theta: np.ndarray = field(repr=False)
    obs_mean: np.ndarray = field(repr=False)
    obs_std: np.ndarray = field(repr=False)
    task: str
    seed: int = 0
    config: dict = field(default_factory=dict, repr=False)
    eval_steps: np.ndarray = field(default_factory=lambda: np.zeros(0, np.int64), repr=False)
    eval_mean: np.ndarray = field(default_factory=lambda: np.zeros(0), repr=False)
    eval_std: np.ndarray = field(default_factory=lambda: np.zeros(0), repr=False)
    versions: dict = field(default_factory=dict, repr=False)

    @property
    def graph(self):
        """The :class:`topokit.LayeredGraph` of a spiking network (None for a baseline)."""
        network = getattr(self.policy, "network", None)
        return None if network is None else network.graph

    @property
    def eval_episodes(self) -> int:
        """Episodes of each evaluation during training."""
        return int(self.config.get("protocol", {}).get("eval_episodes", 10))

    @property
    def max_episode_steps(self) -> int:
        """Episode length limit of the evaluation (the protocol's, capped at the task's)."""
        from snn.tasks import get_task

        limit = get_task(self.task).max_episode_steps
        return int(min(self.config.get("protocol", {}).get("max_episode_steps", limit), limit))

    @property
    def final_mean(self) -> float:
        """Mean reward of the last evaluation of training (NaN when not known)."""
        return float(self.eval_mean[-1]) if len(self.eval_mean) else float("nan")


def software_versions() -> dict:
    """The versions a result depends on: this algorithm and file format, topokit, numpy, gymnasium, mujoco."""
    from importlib.metadata import PackageNotFoundError, version

    import topokit

    from snn.training import ALGORITHM_VERSION

    out = {"algorithm": ALGORITHM_VERSION, "format": FORMAT_VERSION, "topokit": topokit.__version__,
           "numpy": np.__version__}
    for dist in ("gymnasium", "mujoco"):
        try:
            out[dist] = version(dist)
        except PackageNotFoundError:  # pragma: no cover - both are dependencies
            out[dist] = None
    return out


def _policy_parts(policy) -> tuple[dict, dict]:
    """(constructor options, arrays) of a policy, enough to rebuild it exactly."""
    from snn.policies import LinearPolicy, LSTMPolicy, MLPPolicy, SNNPolicy

    if isinstance(policy, SNNPolicy):
        net = policy.network
        options = {"kind": "snn", "obs_dim": policy.obs_dim, "act_dim": policy.act_dim, "train": list(policy.train),
                   "input_scale": policy.input_scale, "output_gain": policy.output_gain, "tonic": policy.tonic,
                   "readout": policy.readout, "models": list(net.models), "unfolds": int(net.unfolds),
                   "synapse": net.synapse}
        arrays = {f"network/{k}": np.asarray(getattr(net, k)) for k in NETWORK_ARRAYS}
        arrays["graph"] = np.array(net.graph.to_json())
        arrays["readout_mean"] = np.asarray(policy.readout_mean, np.float64)
        arrays["readout_std"] = np.asarray(policy.readout_std, np.float64)
        return options, arrays
    if isinstance(policy, (LinearPolicy, MLPPolicy, LSTMPolicy)):
        return dict(policy.config()), {}
    raise PolicyFileError(f"a policy file holds a spiking network or an ARS baseline (linear, mlp, lstm), not a "
                          f"{type(policy).__name__}", "save an SNNPolicy or a baseline of snn.make_baseline")


def _rebuild(options: dict, arrays: dict, where: str):
    from topokit.layered import LayeredGraph

    from snn.network import Network
    from snn.policies import SNNPolicy, make_baseline

    kind = options.get("kind")
    if kind in ("linear", "mlp", "lstm"):
        return make_baseline(kind, options["obs_dim"], options["act_dim"], hidden=options.get("hidden"))
    if kind != "snn":
        raise PolicyFileError(f"{where} holds a policy of kind {kind!r}, which this version cannot rebuild",
                              "load it with the toolkit version that wrote it")
    graph = LayeredGraph.from_json(str(arrays["graph"]))
    net = Network(graph=graph, models=tuple(options["models"]), unfolds=int(options["unfolds"]),
                  synapse=options.get("synapse", "conductance"),
                  **{k: arrays[f"network/{k}"] for k in NETWORK_ARRAYS})
    policy = SNNPolicy(net, int(options["obs_dim"]), int(options["act_dim"]), train=tuple(options["train"]),
                       input_scale=options["input_scale"], output_gain=options["output_gain"], tonic=options["tonic"],
                       calibrate=False, readout=options["readout"])
    mean, std = arrays["readout_mean"], arrays["readout_std"]
    policy.readout_mean = float(mean) if mean.ndim == 0 else mean
    policy.readout_std = float(std) if std.ndim == 0 else std
    return policy


def save_policy(trained, path, *, policy=None) -> Path:
    """Write one trained network to a policy file (``.npz``), atomically, with a checksum.

    Parameters
    ----------
    trained : TrainedPolicy or TrainResult
        What :func:`load_policy` returned, or a :class:`snn.TrainResult` of :func:`snn.train` (then
        ``policy`` is the policy it trained).
    path : str or os.PathLike
        The file to write (its folder is created; ``.npz`` is the suffix to use).
    policy : Policy, optional
        The trained policy, with a ``TrainResult``.

    Returns
    -------
    pathlib.Path
        ``path``.

    Raises
    ------
    snn.errors.PolicyFileError
        A ``TrainResult`` without its policy, a policy that is not the one the result trained, or
        an SB3 baseline's result.

    Examples
    --------
    >>> import os, tempfile
    >>> from snn import LinearPolicy, Protocol, load_policy, save_policy, train
    >>> policy = LinearPolicy(2, 1)
    >>> result = train(policy, "MountainCarContinuous-v0", progress=False,
    ...                protocol=Protocol(steps=2000, eval_every=1000, eval_episodes=2, max_episode_steps=25))
    >>> path = save_policy(result, os.path.join(tempfile.mkdtemp(), "policy.npz"), policy=policy)
    >>> trained = load_policy(path)
    >>> trained.task, bool((trained.theta == result.theta).all()), trained.final_mean == result.final_mean
    ('MountainCarContinuous-v0', True, True)
    """
    if isinstance(trained, TrainedPolicy):
        policy, config, task, seed = trained.policy, trained.config, trained.task, trained.seed
        curve = (trained.eval_steps, trained.eval_mean, trained.eval_std)
    else:
        config = getattr(trained, "config", None)
        if not isinstance(config, dict) or "policy" not in config:
            raise PolicyFileError(f"save_policy takes a TrainedPolicy or a TrainResult, got {type(trained).__name__}",
                                  f"e.g. {_EXAMPLE}")
        if config["policy"].get("kind") in ("ppo", "recurrent-ppo"):
            raise PolicyFileError(f"an SB3 baseline ({config['policy']['kind']}) is not saved as a policy file: its "
                                  "network lives in SB3's own model", "save spiking networks or ARS baselines")
        if policy is None:
            raise PolicyFileError("a TrainResult does not hold its policy (the graph, the constants)",
                                  f"pass the policy it trained: {_EXAMPLE}")
        if policy.config() != config["policy"]:
            raise PolicyFileError("the policy given is not the one this TrainResult trained (their configurations "
                                  "differ)", "pass the very policy given to snn.train")
        task, seed = config["task"], int(config.get("seed", 0))
        curve = (trained.eval_steps, trained.eval_mean, trained.eval_std)
    options, arrays = _policy_parts(policy)
    theta = np.asarray(trained.theta, np.float64)
    if theta.shape != (policy.n_params,):
        raise PolicyFileError(f"theta has shape {theta.shape}, the policy has {policy.n_params} parameters",
                              "pass the parameters trained for this policy")
    meta = {"format": FORMAT, "task": task, "seed": int(seed), "config": config, "policy": options,
            "policy_config": policy.config(), "versions": software_versions()}
    arrays.update({"meta": np.array(json.dumps(meta, sort_keys=True)), "theta": theta,
                   "obs_mean": np.asarray(trained.obs_mean, np.float64), "obs_std": np.asarray(trained.obs_std, np.float64),
                   "eval_steps": np.asarray(curve[0], np.int64), "eval_mean": np.asarray(curve[1], np.float64),
                   "eval_std": np.asarray(curve[2], np.float64)})
    return write_npz(path, arrays, compressed=True)


def load_policy(path) -> TrainedPolicy:
    """Read a policy file written by :func:`save_policy`, checked.

    Parameters
    ----------
    path : str or os.PathLike
        The file (``policy.npz``) or a ``topokit train`` run folder holding one.

    Returns
    -------
    TrainedPolicy
        The policy rebuilt exactly (no calibration is rerun), its parameters, normaliser, task,
        seed, run configuration, evaluation curve and versions.

    Raises
    ------
    snn.errors.PolicyFileError
        No such file, a file that cannot be read (truncated), fails its checksum (edited or
        damaged), is not a policy file, or was written by another algorithm version.

    Examples
    --------
    >>> import os, tempfile
    >>> from snn import load_policy
    >>> path = os.path.join(tempfile.mkdtemp(), "policy.npz")
    >>> with open(path, "wb") as fh:
    ...     _ = fh.write(b"PK not really a policy")
    >>> load_policy(path)
    Traceback (most recent call last):
    ...
    snn.errors.PolicyFileError: ... cannot be read as a policy file (...): truncated, damaged or not a policy .npz; write it again (topokit train or snn.save_policy)
    """
    from snn.training import ALGORITHM_VERSION

    path = Path(path)
    if path.is_dir():
        path = path / "policy.npz"
    if not path.is_file():
        raise PolicyFileError(f"no policy file at {path}", "give a policy .npz or a `topokit train` run folder")
    try:
        arrays, intact = read_npz(path)
    except READ_ERRORS as exc:
        raise PolicyFileError(f"{path} cannot be read as a policy file ({type(exc).__name__}: {exc}): truncated, "
                              "damaged or not a policy .npz", "write it again (topokit train or snn.save_policy)") from None
    if "meta" not in arrays:
        raise PolicyFileError(f"{path} is not a topokit policy file (no 'meta' member)",
                              "give a file written by `topokit train` or snn.save_policy")
    if not intact:
        raise PolicyFileError(f"{path} fails its checksum (damaged or edited)",
                              "write it again (topokit train or snn.save_policy)")
    try:
        meta = json.loads(str(arrays["meta"]))
        foreign = meta.get("format") != FORMAT
    except (ValueError, AttributeError):
        foreign = True
    if foreign:
        raise PolicyFileError(f"{path} is not a topokit policy file (its metadata is not a {FORMAT!r} document)",
                              "give a file written by `topokit train` or snn.save_policy")
    versions = meta.get("versions", {})
    if versions.get("format") != FORMAT_VERSION:
        raise PolicyFileError(f"{path} is a policy file of format version {versions.get('format')}, this toolkit "
                              f"reads version {FORMAT_VERSION}", "load it with the toolkit version that wrote it")
    if versions.get("algorithm") != ALGORITHM_VERSION:
        raise PolicyFileError(f"{path} was written by algorithm version {versions.get('algorithm')}, this toolkit runs "
                              f"version {ALGORITHM_VERSION} (the same parameters would act differently)",
                              "retrain it with this version (topokit train) or use the toolkit version that wrote it")
    try:
        policy = _rebuild(meta["policy"], arrays, str(path))
    except PolicyFileError:
        raise
    except (KeyError, TypeError, ValueError) as exc:
        raise PolicyFileError(f"{path} holds a policy that cannot be rebuilt ({type(exc).__name__}: {exc})",
                              "write it again (topokit train or snn.save_policy)") from None
    if policy.config() != meta["policy_config"]:
        raise PolicyFileError(f"{path}: the rebuilt policy differs from the one saved (configuration mismatch)",
                              "load it with the toolkit version that wrote it")
    return TrainedPolicy(policy=policy, theta=arrays["theta"], obs_mean=arrays["obs_mean"], obs_std=arrays["obs_std"],
                         task=meta["task"], seed=int(meta["seed"]), config=meta["config"],
                         eval_steps=arrays["eval_steps"], eval_mean=arrays["eval_mean"], eval_std=arrays["eval_std"],
                         versions=versions)
