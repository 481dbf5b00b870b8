"""Hyperparameter tuning of one policy family on one task with optuna (TPE sampler, median pruning on
the learning curve or successive halving over seeds), resumable from optuna's SQLite storage.

Every trial trains the policy on each of ``seeds`` (use seeds 1000+ for tuning and report on other seeds)
with the same budget ``steps``; the trial's value is the mean over seeds of the final evaluation
(``metric="final"``) or of the curve's area (``metric="auc"``); ``aggregate="min"`` takes the worst seed
instead of the mean (a failure-aware value: on a sparse-reward task one seed that never finds the
reward sinks the trial). Two pruners stop weak trials early:

- ``"median"``: after every evaluation of seed k the trial reports the current evaluation reward at
  step ``k * steps + trained steps``, so optuna's median pruner compares trials on the same seed at
  the same point of training;
- ``"halving"``: successive halving over seeds (asynchronous, Li et al. 2020): after seed k < last
  the trial reports the mean of its first k + 1 seeds at step k + 1, and goes on to the next seed
  only if that mean is in the best half of the trials that reached the same rung (rungs after 1, 2,
  4, ... seeds), so a trial costs 1 + 1/2 + 1/4 ... seeds on average instead of ``len(seeds)``.

Each trial samples with a TPE sampler seeded by ``sampler_seed`` plus its trial number, unique in its
study (:class:`snn.trial_sampler.TrialSeededSampler`): a resumed study does not propose its first points again, and two
processes tuning one study never share a seed (seeding a process's sampler by the number of trials stored
did: two processes opening the study at the same count proposed the same points). A trial that samples
exactly the parameters of a finished trial (in a discrete space) takes that trial's result without
training (training is deterministic in the parameters and seed).

Several processes may tune one stored study at once: a process starts a trial only while the finished
and running trials are fewer than ``n_trials`` (so none trains a trial beyond the plan), and a
running trial records optuna's heartbeat every :data:`HEARTBEAT_S` seconds; one silent for
:data:`STALE_AFTER_S` (its process was killed or its machine lost) is marked failed by the next
process that opens the study. Such a trial, and one stopped by Ctrl-C or SIGTERM (marked failed at
once), is run again with its parameters, after the points queued before it (optuna's
``RetryHeartbeatStaleTrialCallback``): the retry takes the values of the seeds it had finished and
trains from its first unfinished seed, so an interrupted long trial loses one seed's work. A stop is not
the trial's fault, so a stopped trial is queued again however often it was stopped (a plan that lives
across sessions is stopped at each one); a silent one is queued again while its chain of retries is at
most :data:`RETRIES` long (a trial that kills its process every time is given up).

A search-space entry maps a parameter name to a range:

- ``(low, high)`` -- uniform float (ints if both are ints), ``(low, high, "log")`` -- log-uniform;
- a list -- categorical choices;
- an ``optuna.distributions.BaseDistribution``.

Names: the ARS parameters :data:`ARS_PARAMS` (``top_fraction`` picks b = max(1, round(fraction N)))
and any keyword argument of the policy factory (for a graph: of :meth:`snn.SNNPolicy.from_graph`;
for ``"mlp"``/``"lstm"``/``"linear"``: ``hidden`` where it applies; for a callable
``factory(obs_dim, act_dim, **params)``: its keyword parameters). Fixed settings go in
``ars``/``policy_kwargs``. For the SB3 learners ``"ppo"`` and ``"recurrent-ppo"``
(:func:`snn.sb3.train_sb3`) the names are SB3 options (:func:`snn.sb3.sb3_parameters`), sampled over
rl-baselines3-zoo's hyperparameters for the task, and ``policy_kwargs`` holds fixed options.
Comparisons between families are fair when they get the same ``n_trials``, ``steps`` and ``seeds``.
"""

from __future__ import annotations

import inspect
import math
import sqlite3
import warnings
from contextlib import contextmanager
from dataclasses import asdict, dataclass, replace
from functools import partial
from numbers import Integral
from pathlib import Path

from topokit.errors import ConstraintError, UnknownNameError
from topokit.layered import LayeredGraph
from topokit.validation import Boolean, InstanceOf, Interval, Options, Seeds, validate_params

from snn.tasks import ARSConfig, Protocol, get_task

PRUNERS = ("median", "halving", "none")
#: a running trial's heartbeat period, and the silence after which it is taken for dead (seconds; long, since a
#: process starved of CPU on a loaded machine beats late, and a trial taken for dead loses its running seed)
HEARTBEAT_S, STALE_AFTER_S = 60, 1800
#: how many times a silent trial (its process killed, its machine lost) is run again with its parameters
RETRIES = 3
#: a trial's value over its seeds
AGGREGATES = {"mean": lambda values: sum(values) / len(values), "min": min}
ARS_PARAMS = ("n_directions", "top_directions", "top_fraction", "step_size", "noise")
#: the ARS search space used for every family in the learner study (docs/learner/findings.md)
#: (N <= 4 keeps >= 37 updates in 300k steps of 1000-step episodes)
DEFAULT_SPACE = {"step_size": (0.005, 0.2, "log"), "noise": (0.01, 0.3, "log"), "n_directions": [2, 4],
                 "top_fraction": [0.5, 1.0]}
_FAMILY_PARAMS = {"linear": (), "mlp": ("hidden",), "lstm": ("hidden",)}
#: the PPO search space (for ``"ppo"`` and ``"recurrent-ppo"``), a subset of rl-baselines3-zoo's
#: ``sample_ppo_params`` (rl_zoo3/hyperparams_opt.py) with its ranges; rollouts of 256-2048 steps, as one
#: environment is stepped
SB3_SPACE = {"learning_rate": (1e-5, 2e-3, "log"), "n_steps": [256, 512, 1024, 2048], "batch_size": [32, 64, 128, 256],
             "gamma": [0.95, 0.98, 0.99, 0.995, 0.999], "gae_lambda": [0.9, 0.95, 0.98, 0.99],
             "ent_coef": (1e-8, 0.1, "log"), "clip_range": [0.1, 0.2, 0.3, 0.4], "n_epochs": [1, 5, 10, 20]}


def _distribution(name, spec):
    import optuna.distributions as od

    if isinstance(spec, od.BaseDistribution):
        return spec
    if isinstance(spec, list):
        if not spec:
            raise ConstraintError(f"tuning parameter {name!r} has an empty list of choices")
        return od.CategoricalDistribution(spec)
    if isinstance(spec, tuple) and len(spec) in (2, 3):
        low, high, *rest = spec
        log = bool(rest) and rest[0] == "log"
        if rest and not log:
            raise ConstraintError(f"tuning parameter {name!r}: the third entry of a range may only be 'log', got {rest[0]!r}")
        if not (isinstance(low, (int, float)) and isinstance(high, (int, float))) or not low < high:
            raise ConstraintError(f"tuning parameter {name!r} needs a range (low, high) with low < high, got {spec!r}")
        if log and low <= 0:
            raise ConstraintError(f"tuning parameter {name!r}: a log range needs low > 0, got {low}")
        if isinstance(low, int) and isinstance(high, int) and not isinstance(low, bool):
            return od.IntDistribution(low, high, log=log)
        return od.FloatDistribution(float(low), float(high), log=log)
    raise ConstraintError(f"tuning parameter {name!r}: give (low, high), (low, high, 'log'), a list of choices "
                          f"or an optuna distribution, not {spec!r}")


def _factory(policy, task):
    """``(build(**params) -> Policy, allowed parameter names, label)`` for a graph, a family name or a callable."""
    from snn.policies import BASELINES, SNNPolicy, make_baseline

    obs_dim, act_dim = task.spaces()
    if isinstance(policy, LayeredGraph):
        names = [p for p in inspect.signature(SNNPolicy.from_graph).parameters if p not in ("graph", "obs_dim", "act_dim")]
        return (lambda **kw: SNNPolicy.from_graph(policy, obs_dim, act_dim, **kw)), names, policy.name
    if isinstance(policy, str):
        if policy not in BASELINES:
            raise UnknownNameError("policy family", policy, BASELINES)
        return ((lambda **kw: make_baseline(policy, obs_dim, act_dim, **kw)),
                list(_FAMILY_PARAMS[policy]) + (["n_params"] if policy != "linear" else []), policy)
    if callable(policy):
        params = inspect.signature(policy).parameters
        names = [p for p in params if p not in ("obs_dim", "act_dim")]
        if any(v.kind is inspect.Parameter.VAR_KEYWORD for v in params.values()):
            names = None                 # **kwargs: anything goes
        return (lambda **kw: policy(obs_dim, act_dim, **kw)), names, getattr(policy, "__name__", "policy")
    raise ConstraintError(f"tune needs a LayeredGraph, a baseline name {BASELINES} or a factory "
                          f"f(obs_dim, act_dim, **params), not {type(policy).__name__}")


def check_storage(storage: str | None) -> None:
    """Refuse a ``sqlite:///`` file that exists but is not an optuna database (it is never modified)."""
    if storage is None or not storage.startswith("sqlite:///"):
        return
    path = Path(storage[len("sqlite:///"):])
    if not path.exists() or path.stat().st_size == 0:
        return
    with open(path, "rb") as f:
        head = f.read(16)
    if head != b"SQLite format 3\x00":
        raise ConstraintError(f"the storage file {str(path)!r} is not an SQLite database, so not an optuna study "
                              "store; give a new file name or an optuna database (the file was not touched)")
    try:
        con = sqlite3.connect(f"file:{path}?mode=ro", uri=True)
        try:
            tables = {r[0] for r in con.execute("select name from sqlite_master where type='table'")}
        finally:
            con.close()
    except sqlite3.DatabaseError as exc:
        raise ConstraintError(f"the storage file {str(path)!r} cannot be read as SQLite ({exc}); it was not touched") from exc
    if "studies" not in tables:
        raise ConstraintError(f"the storage file {str(path)!r} is an SQLite database without optuna's tables "
                              f"(has {sorted(tables)[:5]}); give a new file or an optuna database (it was not touched)")


def suggest(trial, space: dict, base: ARSConfig) -> tuple[ARSConfig, dict]:
    """The trial's ARS configuration and policy keyword arguments."""
    values = {name: _suggest_one(trial, name, dist) for name, dist in space.items()}
    fields = {**asdict(base), **{k: values[k] for k in ("n_directions", "top_directions", "step_size", "noise")
                                 if k in values}}
    if "top_fraction" in values:
        fields["top_directions"] = max(1, round(values["top_fraction"] * fields["n_directions"]))
    fields["top_directions"] = min(fields["top_directions"], fields["n_directions"])
    # one ARSConfig from every field at once: a base with b = N = 4 (the Humanoids) and a trial's N = 2 is
    # a valid setting once b follows N, never an invalid step on the way
    return ARSConfig(**fields), {k: v for k, v in values.items() if k not in ARS_PARAMS}


def _suggest_one(trial, name, dist):
    import optuna.distributions as od

    if isinstance(dist, od.CategoricalDistribution):
        return trial.suggest_categorical(name, dist.choices)
    if isinstance(dist, od.IntDistribution):
        return trial.suggest_int(name, dist.low, dist.high, step=dist.step, log=dist.log)
    if isinstance(dist, od.FloatDistribution):
        return trial.suggest_float(name, dist.low, dist.high, step=dist.step, log=dist.log)
    raise ConstraintError(f"tuning parameter {name!r}: unsupported distribution {dist!r}")


@validate_params(n_trials=Interval(Integral, 1), steps=Interval(Integral, 1), seeds=Seeds(count_ok=False),
                 space=InstanceOf(dict, "a dict {parameter: range}", none_ok=True),
                 ars=InstanceOf(ARSConfig, "an ARSConfig", none_ok=True),
                 policy_kwargs=InstanceOf(dict, "a dict of fixed options", none_ok=True),
                 protocol=InstanceOf(Protocol, "a Protocol", none_ok=True), metric=Options(("final", "auc"), "tuning metric"),
                 aggregate=Options(AGGREGATES, "aggregate over seeds"),
                 pruner=Options(PRUNERS, "pruner"), sampler_seed=Interval(Integral, 0), startup_trials=Interval(Integral, 0),
                 progress=Boolean())
def tune(policy, task, *, n_trials: int, steps: int, seeds=(1000,), space: dict | None = None,
         storage: str | None = None, study_name: str | None = None, ars: ARSConfig | None = None,
         policy_kwargs: dict | None = None, protocol: Protocol | None = None, metric: str = "final",
         aggregate: str = "mean",
         pruner: str = "median", sampler_seed: int = 0, startup_trials: int = 5, enqueue=(), progress: bool = True,
         callback=None):
    """Tune the ARS and policy hyperparameters of one policy family (or PPO's) on one task with optuna.

    Every trial trains the policy (:func:`snn.train`, or :func:`snn.sb3.train_sb3` for PPO) on each
    of ``seeds`` with ``steps`` steps;
    its value is the mean over seeds of the final evaluation (``metric="final"``) or of the curve's
    area (``"auc"``). TPE samples the ``space`` (random for the first ``startup_trials`` trials); the
    ``pruner`` stops weak trials early (this module's docstring). A study in ``storage`` is resumable: calling again with the same arguments
    runs only the missing trials. The search-space syntax is in this module's docstring.

    Parameters
    ----------
    policy : LayeredGraph, str or callable
        A :class:`topokit.LayeredGraph` (an SNN on it, keywords of :meth:`snn.SNNPolicy.from_graph`
        tunable), a baseline family ``"linear"``, ``"mlp"`` or ``"lstm"`` (``hidden`` tunable), a
        factory ``factory(obs_dim, act_dim, **params) -> Policy``, or an SB3 learner ``"ppo"`` or
        ``"recurrent-ppo"`` (SB3 options tunable; needs the ``baselines`` extra).
    task : Task or str
        The task.
    n_trials : int
        Total number of finished (complete or pruned) trials the study should have (>= 1); a process
        starts no trial while the finished and running ones (of every process) reach it.
    steps : int
        Training steps per seed and trial (at least one ARS update).
    seeds : sequence of int, default (1000,)
        Training seeds of every trial (tune on seeds other than those you report).
    space : dict, optional
        ``{name: range}`` of ARS parameters (:data:`ARS_PARAMS`) and policy keywords: ``(low,
        high)``, ``(low, high, "log")``, a list of choices or an optuna distribution. Default:
        :data:`DEFAULT_SPACE` (step size, noise, N and the top fraction); for PPO :data:`SB3_SPACE`.
    storage : str, optional
        An optuna storage URL, e.g. ``"sqlite:///tune.db"``. Default: in memory (not resumable).
    study_name : str, optional
        Default: ``"<policy label>-<task>"``.
    ars : ARSConfig, optional
        The ARS setting the sampled values replace. Default: the task's. Not for PPO.
    policy_kwargs : dict, optional
        Fixed keywords of the policy factory (for PPO: fixed SB3 options).
    protocol : Protocol, optional
        Evaluation schedule; its ``steps`` is replaced by ``steps``. Default: 2 episodes every
        ``steps // 10`` steps.
    metric : {'final', 'auc'}, default 'final'
        What a trial's value aggregates over seeds.
    aggregate : {'mean', 'min'}, default 'mean'
        The trial's value over its seeds: their mean, or their minimum (the worst seed; with the
        halving pruner each rung compares the worst seed so far).
    pruner : {'median', 'halving', 'none'}, default 'median'
        ``"median"``: optuna's median pruner on the learning curve of each seed; ``"halving"``:
        successive halving over seeds (each rung keeps the better half; needs >= 2 seeds to prune
        anything); ``"none"``: every trial runs every seed.
    sampler_seed : int, default 0
        Seed of the TPE sampler.
    startup_trials : int, default 5
        Trials sampled at random before TPE models the space.
    enqueue : sequence of dict, default ()
        Parameter dicts tried first when the study is new (e.g. known defaults); give every
        compared family the same ones.
    progress : bool, default True
        Print one line per finished trial.
    callback : callable, optional
        ``callback(study, trial)`` after each trial.

    Returns
    -------
    optuna.study.Study
        The study; ``best_params`` are the winning values, ``best_trial.user_attrs["ars"]`` the
        full ARS setting (for PPO ``user_attrs["options"]``, the SB3 options over the zoo's).

    Raises
    ------
    topokit.errors.ConstraintError
        An empty or malformed search space, ``n_trials < 1``, no seeds, a budget smaller than one ARS
        update, ``ars`` given for PPO, a storage file that is not an optuna database, or a stored study
        run with other arguments.
    topokit.errors.UnknownNameError
        An unknown metric, policy family or tuning parameter.

    References
    ----------
    .. [1] Akiba, T., Sano, S., Yanase, T., Ohta, T. & Koyama, M. (2019). Optuna: a next-generation
       hyperparameter optimization framework. Proc. KDD 2019, 2623-2631.
    .. [2] Bergstra, J., Bardenet, R., Bengio, Y. & Kegl, B. (2011). Algorithms for
       hyper-parameter optimization. NeurIPS 24.
    .. [3] Mania, H., Guy, A. & Recht, B. (2018). Simple random search provides a competitive
       approach to reinforcement learning. arXiv:1803.07055 (NeurIPS 2018).
    .. [4] Li, L., Jamieson, K., Rostamizadeh, A., Gonina, E., Ben-tzur, J., Hardt, M., Recht, B. &
       Talwalkar, A. (2020). A system for massively parallel hyperparameter tuning. MLSys 2020.

    Examples
    --------
    Two trials of the linear policy on MountainCar, 2,000 steps each:

    >>> from snn import Protocol, tune
    >>> protocol = Protocol(eval_every=1000, eval_episodes=1, max_episode_steps=25)
    >>> study = tune("linear", "MountainCarContinuous-v0", n_trials=2, steps=2000, protocol=protocol,
    ...              progress=False)
    >>> [trial.state.name for trial in study.trials]
    ['COMPLETE', 'COMPLETE']
    >>> sorted(study.best_params)
    ['n_directions', 'noise', 'step_size', 'top_fraction']
    >>> sorted(study.best_trial.user_attrs["ars"])
    ['n_directions', 'noise', 'reward_shift', 'step_size', 'top_directions']
    """
    import optuna

    from snn.sb3 import SB3_BASELINES, sb3_options, sb3_parameters
    from snn.trial_sampler import TrialSeededSampler

    task = get_task(task)
    sb3 = isinstance(policy, str) and policy in SB3_BASELINES
    space = dict((SB3_SPACE if sb3 else DEFAULT_SPACE) if space is None else space)
    if not space:
        raise ConstraintError("the search space is empty: give at least one parameter to tune "
                              f"(e.g. snn.tuning.DEFAULT_SPACE = {DEFAULT_SPACE})")
    seeds = list(seeds)
    if sb3 and ars is not None:
        raise ConstraintError(f"ars sets the ARS learner; {policy!r} is trained by SB3: give its options in space "
                              "(tuned) or policy_kwargs (fixed)")
    build, allowed, label = (None, list(sb3_parameters(policy)), policy) if sb3 else _factory(policy, task)
    known = allowed if sb3 else list(ARS_PARAMS) + (allowed or [])
    for name in space:
        if allowed is not None and name not in known:  # allowed None: a factory taking **kwargs
            raise UnknownNameError("tuning parameter", name, known)
    dists = {name: _distribution(name, spec) for name, spec in space.items()}
    base = sb3_options(policy, task) if sb3 else (ars or task.ars)
    protocol = protocol or Protocol(steps=steps, eval_every=max(1, steps // 10), eval_episodes=2)
    protocol = replace(protocol, steps=int(steps))
    if not sb3:
        _check_budget(task, protocol, _smallest(dists.get("n_directions"), base.n_directions))
    check_storage(storage)
    policy_kwargs = dict(policy_kwargs or {})
    for name in policy_kwargs if sb3 else ():
        if name not in allowed:
            raise UnknownNameError("fixed SB3 option (policy_kwargs)", name, allowed)
    setting = {"task": task.name, "policy": label, "steps": int(steps), "seeds": seeds, "metric": metric,
               "space": {k: repr(v) for k, v in sorted(dists.items())},
               "fixed_policy": repr(sorted(policy_kwargs.items())),
               **({"sb3_base": repr(sorted(base.items()))} if sb3 else {"ars_base": repr(base)}),
               **({"pruner": pruner} if pruner != "median" else {}),
               **({"aggregate": aggregate} if aggregate != "mean" else {})}  # studies made before pruners had names stay resumable
    optuna.logging.set_verbosity(optuna.logging.WARNING)
    study = _open_study(_storage(storage), study_name or f"{label}-{task.name}", setting, dists, enqueue,
                        sampler=TrialSeededSampler(partial(optuna.samplers.TPESampler, n_startup_trials=startup_trials),
                                                   seed=sampler_seed),
                        pruner=_pruner(pruner, steps))
    learner = _Learner(policy if sb3 else None, build, task, protocol, dists, base, policy_kwargs)
    objective = partial(_objective, learner=learner, seeds=seeds, steps=steps, metric=metric, pruner=pruner,
                        aggregate=AGGREGATES[aggregate])
    with _quiet_experimental():
        optuna.storages.fail_stale_trials(study)   # each is queued again (_storage's callback)
        _retry_interrupted(study)
    states = optuna.trial.TrialState
    finished, taken = (states.COMPLETE, states.PRUNED), (states.COMPLETE, states.PRUNED, states.RUNNING)
    done = len(study.get_trials(deepcopy=False, states=finished))
    todo = max(0, n_trials - len(study.get_trials(deepcopy=False, states=taken)))
    if todo:
        # stop when the storage holds n_trials finished or running trials, also those of another process
        # tuning the same study at the same time (each process alone would run its own todo)
        callbacks = [optuna.study.MaxTrialsCallback(n_trials, states=taken)] + ([callback] if callback else [])
        if progress:
            callbacks.append(_printer(done, n_trials))
        study.optimize(objective, n_trials=todo, callbacks=callbacks, gc_after_trial=False)
    return study


def _check_budget(task, protocol: Protocol, n_directions: int) -> None:
    """Refuse a trial budget below one ARS update (2 N episodes) with the smallest N of the space."""
    length = min(protocol.max_episode_steps, task.max_episode_steps)
    per_update = 2 * n_directions * length
    if protocol.steps < per_update:
        raise ConstraintError(f"a trial budget of {protocol.steps} steps is smaller than one ARS update of {task.name} "
                              f"(2 N x episode length = 2 x {n_directions} x {length} = {per_update} steps); "
                              "give more steps, a smaller n_directions or a shorter max_episode_steps")


def _storage(url: str | None):
    """optuna's storage at ``url`` with the heartbeat of running trials (this module's docstring); None:
    in memory."""
    import optuna

    if url is None:
        return None
    with _quiet_experimental():
        return optuna.storages.RDBStorage(url, heartbeat_interval=HEARTBEAT_S, grace_period=STALE_AFTER_S,
                                          heartbeat_stale_trial_callback=_retry())


def _retry(max_retry: int | None = RETRIES):
    """optuna's callback that queues a failed trial again (WAITING), with its parameters and user attributes
    (its finished seeds' values), up to ``max_retry`` times along one trial's chain of retries (None: always)."""
    import optuna

    return optuna.storages.RetryHeartbeatStaleTrialCallback(max_retry=max_retry)


def _retry_interrupted(study) -> None:
    """Queue again every trial that Ctrl-C or SIGTERM stopped (user attribute ``interrupted``; optuna marks
    it failed) and that has no retry yet, however long its chain of retries (a stop is not the trial's fault)."""
    import optuna

    trials = study.get_trials(deepcopy=False)
    retried = {n for t in trials for n in t.system_attrs.get("retry_history", ())}
    for trial in trials:
        if trial.state == optuna.trial.TrialState.FAIL and trial.user_attrs.get("interrupted") \
                and trial.number not in retried:
            _retry(max_retry=None)(study, trial)


@contextmanager
def _quiet_experimental():
    """optuna's heartbeat, without its ExperimentalWarning (a feature since optuna 2.9, used as documented)."""
    import optuna

    with warnings.catch_warnings():
        warnings.simplefilter("ignore", optuna.exceptions.ExperimentalWarning)
        yield


def _open_study(storage, name: str, setting: dict, dists: dict, enqueue, *, sampler, pruner):
    """The optuna study ``name`` with ``sampler`` and ``pruner``: new (``setting`` stored, ``enqueue``
    queued) or resumed, refused when it was stored with another setting (every differing key named)."""
    import optuna

    study = optuna.create_study(storage=storage, study_name=name, direction="maximize", load_if_exists=True,
                                sampler=sampler, pruner=pruner)
    stored = study.user_attrs.get("setting")
    if stored is None:
        study.set_user_attr("setting", setting)
        for params in enqueue:
            unknown = sorted(set(params) - set(dists))
            if unknown:
                raise UnknownNameError("enqueued tuning parameter", unknown[0], dists)
            study.enqueue_trial(dict(params))
    elif stored != setting:
        diff = "; ".join(f"{k}: stored {stored.get(k)!r}, given {setting.get(k)!r}"
                         for k in sorted(set(setting) | set(stored)) if stored.get(k) != setting.get(k))
        raise ConstraintError(f"the stored study {name!r} was run with another setting ({diff}); "
                              "resume it with the same arguments or give another study_name (nothing was changed)")
    return study


@dataclass(frozen=True)
class _Learner:
    """What a trial trains: an SB3 learner (``sb3`` its name) or an ARS policy (``build`` its factory)."""

    sb3: str | None
    build: object
    task: object
    protocol: Protocol
    dists: dict
    base: object
    policy_kwargs: dict

    def __call__(self, trial):
        """``fit(seed, on_eval) -> TrainResult`` with the trial's sampled setting."""
        from snn.sb3 import train_sb3
        from snn.training import train

        if self.sb3:
            options = {**self.policy_kwargs, **{n: _suggest_one(trial, n, d) for n, d in self.dists.items()}}
            trial.set_user_attr("options", options)
            return lambda seed, on_eval: train_sb3(self.sb3, self.task, seed=seed, protocol=self.protocol,
                                                   options=options, on_eval=on_eval)
        trial_ars, kw = suggest(trial, self.dists, self.base)
        trial.set_user_attr("ars", {k: getattr(trial_ars, k) for k in trial_ars.__dataclass_fields__})
        pol = self.build(**{**self.policy_kwargs, **kw})
        return lambda seed, on_eval: train(pol, self.task, seed=seed, ars=trial_ars, protocol=self.protocol,
                                           progress=False, on_eval=on_eval)


def _objective(trial, *, learner: _Learner, seeds, steps: int, metric: str, pruner: str, aggregate) -> float:
    """A trial's value: ``aggregate`` over ``seeds`` of the final reward (or AUC), pruned on the
    learning curve (``median``) or on the running aggregate after each seed (``halving``)."""
    import optuna

    fit = learner(trial)
    same = _finished_twin(trial)
    if same is not None:
        return _replay(trial, same, seeds)
    # a retry of an interrupted trial holds the values of the seeds that trial finished (its user attributes)
    finished = {seed: trial.user_attrs[f"seed{seed}"] for seed in seeds if f"seed{seed}" in trial.user_attrs}
    if trial.user_attrs.get("interrupted"):
        trial.set_user_attr("interrupted", False)   # inherited from the trial this one retries
    values = []
    for k, seed in enumerate(seeds):
        def report(step, mean, std, k=k):
            trial.report(mean, k * steps + int(step))
            if step > 0 and trial.should_prune():
                raise optuna.TrialPruned()
        if seed in finished:
            values.append(finished[seed])
        else:
            try:
                res = fit(seed, report if pruner == "median" else None)
            except KeyboardInterrupt:
                trial.set_user_attr("interrupted", True)   # queued again by the next tune() of the study
                raise
            values.append(res.final_mean if metric == "final" else res.auc)
            trial.set_user_attr(f"seed{seed}", values[-1])
        if pruner == "halving" and k + 1 < len(seeds):
            trial.report(aggregate(values), k + 1)
            if trial.should_prune():
                raise optuna.TrialPruned()
    return float(aggregate(values))


def _finished_twin(trial):
    """A finished trial of the study with exactly ``trial``'s parameters, or None. Training is deterministic
    in (parameters, seed), so a twin's result is this trial's: samplers that restart from the same seed
    (a resumed or a second process) can propose a point again."""
    import optuna

    finished = (optuna.trial.TrialState.COMPLETE, optuna.trial.TrialState.PRUNED)
    return next((t for t in trial.study.get_trials(deepcopy=False, states=finished)
                 if t.number != trial.number and t.params == trial.params), None)


def _replay(trial, twin, seeds) -> float:
    """``twin``'s outcome as ``trial``'s, without training: its per-seed values, its value, or its pruning."""
    import optuna

    trial.set_user_attr("twin_of", twin.number)
    for seed in seeds:
        if f"seed{seed}" in twin.user_attrs:
            trial.set_user_attr(f"seed{seed}", twin.user_attrs[f"seed{seed}"])
    if twin.state == optuna.trial.TrialState.PRUNED:
        raise optuna.TrialPruned()
    return float(twin.value)


def _pruner(name: str, steps: int):
    """The optuna pruner called ``name`` (this module's docstring)."""
    import optuna

    if name == "median":
        return optuna.pruners.MedianPruner(n_startup_trials=3, n_warmup_steps=max(1, steps // 3))
    if name == "halving":
        return optuna.pruners.SuccessiveHalvingPruner(min_resource=1, reduction_factor=2, min_early_stopping_rate=0)
    return optuna.pruners.NopPruner()


def _smallest(dist, default: int) -> int:
    if dist is None:
        return int(default)
    if hasattr(dist, "choices"):
        return int(min(dist.choices))
    return int(math.floor(dist.low))


def _printer(done: int, total: int):
    count = [done]

    def cb(study, trial):
        count[0] += 1
        best = study.best_value if any(t.value is not None for t in study.trials if t.state.name == "COMPLETE") else float("nan")
        print(f"[tune {study.study_name}] trial {count[0]}/{total} {trial.state.name.lower()} "
              f"value={trial.value if trial.value is not None else float('nan'):.2f} best={best:.2f} "
              f"params={trial.params}", flush=True)
    return cb
