"""Benchmark tasks and their ARS defaults.

Defaults learn in their budget: every default chosen by hand gives at least 30 ARS updates within the
paper's 300k steps (one update costs up to 2N x max_episode_steps, so N <= 5 for 1000-step episodes;
``tests/snn/test_defaults.py``); one a confirmation race chose gives at least 10 (no FewUpdatesWarning),
its learning measured by the race (MountainCar's mlp, N = 8: 51-59 updates on 10 seeds, 97.9). The ARS paper's V2-t settings (Mania, Guy & Recht 2018, Table 9:
HalfCheetah N=32, b=4, alpha=0.02, nu=0.03; Humanoid N=230, b=230, alpha=0.02, nu=0.0075 with the
survival bonus (5 per step) subtracted during training only) left about 5 and fewer than 1 update
in 300k steps. HalfCheetah has per-family defaults (:meth:`Task.ars_for`, keyed by
``Policy.config()["kind"]``) from the shared tuning plan of Table 1's rows (``topokit study tune``,
the rule in the comment above ``_HALFCHEETAH``);
Humanoid's snn, mlp and lstm families have their defaults from the same plan and races (above
``_HUMANOID_FAMILY``); its task-wide setting is the ARS paper's alpha/nu/shift with N=b=4 (not measured). HumanoidStandup and
MountainCarContinuous are not in the ARS paper: HumanoidStandup uses Humanoid's step/noise with
N=b=4 (no shift, it has no termination), MountainCarContinuous a small N=4, b=2 and a large
noise nu=0.3 (its reward is sparse: small perturbations never reach the flag and ARS then only
learns to stop pushing; measured here, nu = 0.1-0.3 reach it in every seed tried, 0.05 rarely). The paper's protocol (Wang et al. 2024, Section 4.1):
300k training steps, an evaluation of 10 noise-free episodes every 10k steps, 10 seeds, at most
1000 steps per episode. The -v4 versions are closer to the paper's -v2 environments.

Provenance: every default says where it comes from (:meth:`Task.provenance_of`: which tuning study and
trial); one without a line was never tuned, and :func:`snn.train` / :func:`snn.score` warn
(:class:`snn.errors.UntunedDefaultWarning`) naming the ``topokit study tune`` command that tunes it.

Budget: :func:`updates_within` is the arithmetic; :func:`snn.train` warns (FewUpdatesWarning) when
a budget allows fewer than 10 updates.
"""

from __future__ import annotations

import os
import sys
import tempfile
import warnings
from contextlib import contextmanager
from dataclasses import asdict, dataclass, field

from topokit.errors import ConstraintError, UnknownNameError
from topokit.validation import Constraint, check_number

from snn.encoding import check_box


@dataclass(frozen=True)
class ARSConfig:
    """Hyperparameters of Augmented Random Search V2-t (Mania, Guy & Recht 2018, Algorithm 2).

    Per update, ARS plays ``2 N`` episodes (the antithetic pairs ``theta +- nu delta_k``), keeps the
    ``b`` best directions and steps ``theta <- theta + alpha / (b sigma_R) sum_k (r+_k - r-_k)
    delta_k`` (:mod:`snn.ars`). Each task has its own defaults (:attr:`Task.ars`,
    :meth:`Task.ars_for`); these class defaults are the ARS paper's HalfCheetah scale.

    Parameters
    ----------
    n_directions : int, default 8
        N: the number of random directions per update (>= 1).
    top_directions : int, default 4
        The number b of directions, those with the largest ``max(r+, r-)``, used in the step
        (1 <= b <= N).
    step_size : float, default 0.02
        The step size alpha (> 0).
    noise : float, default 0.03
        The scale nu of the parameter perturbations (> 0).
    reward_shift : float, default 0.0
        Subtracted from every training reward (the ARS paper's survival-bonus removal on Humanoid);
        evaluations use the raw reward.

    See Also
    --------
    snn.train : Trains a policy with these settings.

    References
    ----------
    .. [1] Mania, H., Guy, A. & Recht, B. (2018). Simple random search provides a competitive
       approach to reinforcement learning. arXiv:1803.07055 (NeurIPS 2018).

    Examples
    --------
    >>> from snn import ARSConfig
    >>> ARSConfig(n_directions=4, top_directions=2, noise=0.3)
    ARSConfig(n_directions=4, top_directions=2, step_size=0.02, noise=0.3, reward_shift=0.0)
    """

    n_directions: int = 8
    top_directions: int = 4
    step_size: float = 0.02
    noise: float = 0.03
    reward_shift: float = 0.0

    def __post_init__(self):
        check_number("n_directions", self.n_directions, low=1, integer=True)
        check_number("top_directions", self.top_directions, low=1, high=self.n_directions, integer=True)
        check_number("step_size", self.step_size, low=0, low_inclusive=False)
        check_number("noise", self.noise, low=0, low_inclusive=False)
        check_number("reward_shift", self.reward_shift)


class ARSOverrides(Constraint):
    """An :class:`ARSConfig`, or a dict of some of its fields (overriding each entry's family default),
    each field checked as :class:`ARSConfig` checks it; None for the defaults."""

    none_ok = True

    def check(self, name, value):
        if isinstance(value, ARSConfig):
            return value
        if not isinstance(value, dict):
            raise ConstraintError(f"{name} must be an ARSConfig or a dict of its fields, got {type(value).__name__}")
        known = [f for f in ARSConfig.__dataclass_fields__]
        for key in value:
            if key not in known:
                raise UnknownNameError(f"field of {name}", key, known)
        ARSConfig(**{**asdict(ARSConfig(n_directions=10**6, top_directions=1)), **value})  # each field's own check
        return value

    def valid(self):
        return {"noise": 0.1}

    def invalid(self):
        return [3, {"no_such_field": 1}, {"n_directions": 0}, {"step_size": float("nan")}]


#: every default ARS setting chosen by hand gives at least this many updates within DEFAULT_BUDGET steps
#: (episodes at their limit); one a confirmation race chose at least WARN_UPDATES: its race measured it
MIN_DEFAULT_UPDATES = 30
#: train() warns (FewUpdatesWarning) when a budget allows fewer updates than this
WARN_UPDATES = 10
DEFAULT_BUDGET = 300_000


def updates_within(ars: ARSConfig, steps: int, episode_steps: int) -> float:
    """ARS updates a budget allows at most episode length (2N episodes per update; early
    terminations, e.g. on Humanoid, only give more)."""
    return steps / (2 * ars.n_directions * episode_steps)


@dataclass(frozen=True)
class Protocol:
    """Training budget and evaluation schedule of a run (defaults: Wang et al. 2024, Section 4.1).

    The paper trains for 300k environment steps and evaluates 10 noise-free episodes every 10k
    steps, each episode at most 1000 steps (:func:`snn.train` documents the schedule exactly).

    Parameters
    ----------
    steps : int, default 300000
        Training environment steps (evaluation episodes do not count).
    eval_every : int, default 10000
        Evaluate whenever another ``eval_every`` steps have been trained (and at steps 0 and at the
        end).
    eval_episodes : int, default 10
        Episodes per evaluation.
    max_episode_steps : int, default 1000
        Episode length limit (the task's own limit applies if it is shorter).

    Raises
    ------
    topokit.errors.ConstraintError
        A field below 1.

    References
    ----------
    .. [1] Wang, Y. et al. (2024). Brain topology improved spiking neural network for efficient
       reinforcement learning of continuous control. Front. Neurosci. 18:1325062.
       https://doi.org/10.3389/fnins.2024.1325062

    Examples
    --------
    >>> from snn import Protocol
    >>> Protocol()
    Protocol(steps=300000, eval_every=10000, eval_episodes=10, max_episode_steps=1000)
    >>> Protocol(steps=2000, eval_every=1000, eval_episodes=2, max_episode_steps=25).steps
    2000
    >>> Protocol(steps=0)
    Traceback (most recent call last):
    ...
    topokit.errors.ConstraintError: every Protocol field must be >= 1 (a zero budget, interval or episode
    length trains nothing or never ends); got {'steps': 0}
    """

    steps: int = 300_000
    eval_every: int = 10_000
    eval_episodes: int = 10
    max_episode_steps: int = 1000

    def __post_init__(self):
        for name, value in asdict(self).items():
            check_number(f"Protocol {name}", value, integer=True)
        small = {k: v for k, v in asdict(self).items() if v < 1}
        if small:
            raise ConstraintError(f"every Protocol field must be >= 1 (a zero budget, interval or episode length "
                                  f"trains nothing or never ends); got {small}")


@dataclass(frozen=True)
class Task:
    """A benchmark task: a gymnasium environment with its episode limit and ARS defaults.

    The shipped tasks are in :data:`TASKS` (look them up with :func:`get_task`); the defaults and
    why they were chosen are in this module's docstring.

    Parameters
    ----------
    name : str
        The name users type (``score(..., task=name)``, ``--task`` on the command line).
    env_id : str
        The gymnasium id passed to ``gymnasium.make``.
    ars : ARSConfig
        The default ARS setting of every policy family without its own.
    max_episode_steps : int, default 1000
        The task's episode length limit.
    env_kwargs : dict, optional
        Keywords of ``gymnasium.make``. Default: none.
    family_ars : dict of {str: ARSConfig}, optional
        Per policy family (``Policy.config()["kind"]``: ``snn``, ``linear``, ``mlp``, ``lstm``) an
        ARS default that replaces ``ars``. Default: none.
    provenance : dict of {str: str}, optional
        Where each default comes from (which tuning study and trial), one line per family with its
        own default and ``"default"`` for ``ars``; a default without a line was never tuned, and
        :func:`snn.train` warns when it uses one (:class:`snn.errors.UntunedDefaultWarning`).

    References
    ----------
    .. [1] Mania, H., Guy, A. & Recht, B. (2018). Simple random search provides a competitive
       approach to reinforcement learning. arXiv:1803.07055 (NeurIPS 2018).
    .. [2] Wang, Y. et al. (2024). Brain topology improved spiking neural network for efficient
       reinforcement learning of continuous control. Front. Neurosci. 18:1325062.
       https://doi.org/10.3389/fnins.2024.1325062

    Examples
    --------
    >>> from snn import get_task
    >>> task = get_task("MountainCarContinuous-v0")
    >>> task.env_id, task.max_episode_steps
    ('MountainCarContinuous-v0', 999)
    >>> task.ars
    ARSConfig(n_directions=4, top_directions=2, step_size=0.02, noise=0.3, reward_shift=0.0)
    """

    name: str
    env_id: str
    ars: ARSConfig
    max_episode_steps: int = 1000
    env_kwargs: dict = field(default_factory=dict)
    family_ars: dict = field(default_factory=dict)   # policy family ("snn", "mlp", ...) -> its ARS default
    provenance: dict = field(default_factory=dict)   # "default" or a family of family_ars -> where it comes from

    def provenance_of(self, family: str | None) -> str | None:
        """Return where the ARS default of ``family`` (:meth:`ars_for`) comes from.

        Parameters
        ----------
        family : str or None
            A policy family (``snn``, ``linear``, ``mlp``, ``lstm``) or None for the task-wide default.

        Returns
        -------
        str or None
            The tuning study and trial that produced the default, or None if none did.

        Examples
        --------
        >>> from snn import get_task
        >>> get_task("HumanoidStandup-v4").provenance_of("snn") is None
        True
        """
        return self.provenance.get(family if family in self.family_ars else "default")

    def warn_if_untuned(self, family: str | None, stacklevel: int = 3) -> None:
        """Warn (:class:`snn.errors.UntunedDefaultWarning`) if the default of ``family`` was never tuned.

        Parameters
        ----------
        family : str or None
            A policy family, as in :meth:`provenance_of`.
        stacklevel : int, default 3
            Passed to :func:`warnings.warn` (3: the caller of the function that calls this).
        """
        if self.provenance_of(family) is None:
            from snn.errors import UntunedDefaultWarning

            row = _STUDY_ROW.get(family, "NET-46")
            warnings.warn(UntunedDefaultWarning(
                f"the ARS default of the {family or 'default'} family on {self.name} was never tuned; "
                f"`topokit study tune --tasks {self.name} --architectures {row}` tunes one "
                "(or give ars= / the ARS flags)"), stacklevel=stacklevel)

    def ars_for(self, family: str | None) -> ARSConfig:
        """Return the default ARS setting of a policy family on this task.

        Parameters
        ----------
        family : str or None
            A policy family, ``Policy.config()["kind"]`` (``snn``, ``linear``, ``mlp``, ``lstm``);
            None, or a family without its own default, gives :attr:`ars`.

        Returns
        -------
        ARSConfig
            The family's default.

        Examples
        --------
        >>> from snn import get_task
        >>> task = get_task("HalfCheetah-v5")
        >>> task.ars_for("mlp").n_directions, round(task.ars_for("mlp").step_size, 5)
        (4, 0.00539)
        >>> task.ars_for("linear") == task.ars
        True
        """
        return self.family_ars.get(family, self.ars)

    def make(self):
        """Make a fresh environment of the task, unwrapped.

        gymnasium's wrappers are removed (``.unwrapped``): episode limits are enforced by the
        rollouts (:class:`snn.RolloutWorker`), observations and actions are checked there.
        gymnasium's "is out of date" warning is silenced: the ``-v4`` tasks are chosen on purpose
        (they are the closest to the paper's ``-v2``, see this module's docstring).

        Returns
        -------
        gymnasium.Env
            The new environment; close it when done.

        Examples
        --------
        >>> from snn import get_task
        >>> env = get_task("MountainCarContinuous-v0").make()
        >>> env.observation_space.shape, env.action_space.shape
        ((2,), (1,))
        >>> env.close()
        """
        import gymnasium as gym

        with _drop_native_stderr_lines("settotalmass"), warnings.catch_warnings():
            warnings.filterwarnings("ignore", message=".*is out of date", category=DeprecationWarning)
            return gym.make(self.env_id, **self.env_kwargs).unwrapped

    def spaces(self) -> tuple[int, int]:
        """Return the observation and action sizes, checking that both spaces are flat Boxes.

        Returns
        -------
        tuple of (int, int)
            ``(obs_dim, act_dim)``, the sizes policies for this task need.

        Raises
        ------
        snn.errors.SpecMismatchError
            A space that is not a flat Box, or an unbounded action space.

        Examples
        --------
        >>> from snn import get_task
        >>> get_task("MountainCarContinuous-v0").spaces()
        (2, 1)
        """
        env = self.make()
        try:
            return check_box(env.observation_space, "observation"), check_box(env.action_space, "action")
        finally:
            env.close()


@contextmanager
def _drop_native_stderr_lines(pattern: str):
    """Capture file descriptor 2 (MuJoCo's C-level compiler warnings go there) while the block runs and
    re-emit every non-blank line except those containing ``pattern`` (HalfCheetah's XML triggers a deprecation
    warning of MuJoCo >= 3.3 on every environment creation)."""
    try:
        fd = sys.stderr.fileno()
    except (AttributeError, OSError, ValueError):  # no real stderr (e.g. some notebooks): nothing to do
        yield
        return
    sys.stderr.flush()
    saved = os.dup(fd)
    with tempfile.TemporaryFile() as capture:
        os.dup2(capture.fileno(), fd)
        try:
            yield
        finally:
            sys.stderr.flush()
            os.dup2(saved, fd)
            os.close(saved)
            capture.seek(0)
            kept = [line for line in capture.read().decode(errors="replace").splitlines(keepends=True)
                    if pattern not in line and line.strip()]
            if kept:
                sys.stderr.write("".join(kept))


# Learner study (docs/learner/findings.md): N <= 5 gives >= 30 updates in 300k steps of 1000-step episodes.
# HalfCheetah (issue 31's plan, docs/study/tuning/HalfCheetah-v4.db: 16 trials, 300k steps, tuning seeds
# 1000-1002, mean objective, successive halving): a family's default is the setting with the best mean over
# the tuning seeds of every row of the family, among the settings each of them ran on all three seeds. The
# snn family has four rows (NET-31/46/49, NET-Rand); only the enqueued trial 0 ran on all three seeds in
# each (the old snn default, N=2, b=2, alpha 0.02, nu 0.042, was trial 1 and pruned in all four), so snn
# keeps the task-wide setting. A row's own best (NET-46's trial 14) is tuned to that one topology: as a
# family default it would favour it over the nulls of issue 32's design. mlp and lstm have one row each:
# their best trial, its exact values. Then the confirmation stage (docs/study/tuning/confirm/HalfCheetah-v4,
# brain_topokit.study.confirm: each family's default and 4 of its best trials raced on every row of the family
# on seeds 1100-1102) kept the snn and mlp defaults and replaced lstm's (trial 13: 417 there) by trial 1
# (1265; N=2, b=2, alpha 0.02, nu 0.042). -v5 shares -v4's defaults (not tuned on -v5).
_HALFCHEETAH = ARSConfig(4, 2, 0.02, 0.03)
_HALFCHEETAH_FAMILY = {"snn": _HALFCHEETAH, "mlp": ARSConfig(4, 2, 0.005386206540096608, 0.012993886335421081),
                       "lstm": ARSConfig(2, 2, 0.02, 0.042)}
_HUMANOID = ARSConfig(4, 4, 0.02, 0.0075, reward_shift=5.0)  # ARS paper's alpha/nu/shift, N=230 -> 4 (unmeasured)
# Humanoid (the same plan as HalfCheetah's, docs/study/tuning/Humanoid-v4.db): the snn family's race by row
# (confirm/Humanoid-v4/snn.json: the default and each row's best, on every row, seeds 1100-1102) chose NET-31's
# trial 13 (mean 492 over 12 runs; the default 388), the candidate its three brain rows liked best (NET-Rand 368
# there; at NET-49's trial 14 NET-Rand scored 514 on the report's seeds, docs/study/tuning/sensitivity). The
# race weighted by kind (brain rows and NET-Rand alike; trial 13 the incumbent) chose NET-31's trial 19. The mlp
# race (confirm/Humanoid-v4/mlp.json) chose MLP-ARS's trial 19, the lstm race (lstm.json) LSTM-ARS's trial 1, the
# snn default enqueued as every plan's second point. -v5 shares -v4's defaults (not tuned on -v5).
_HUMANOID_FAMILY = {"snn": ARSConfig(2, 2, 0.01746775534588929, 0.08266756093074355, reward_shift=5.0),
                    "mlp": ARSConfig(4, 2, 0.008674288579514003, 0.09070010198703858, reward_shift=5.0),
                    "lstm": ARSConfig(2, 2, 0.01746775534588929, 0.08266756093074355, reward_shift=5.0)}
_STANDUP = ARSConfig(4, 4, 0.02, 0.0075)                     # (unmeasured)
_MOUNTAINCAR = ARSConfig(4, 2, 0.02, 0.3)                    # N=8 -> 4 (37 updates)
# MountainCar: the learner study's setting for every family, until every ARS row's plan (docs/study/tuning,
# as HalfCheetah's) and its confirmation stage (docs/study/tuning/confirm/MountainCarContinuous-v0): it kept
# the setting for the snn family (its challengers, each a row's best, missed the flag on other rows' seeds) and
# gave mlp and lstm their trial 13. A second plan with N up to 16 and noise from 0.01 (episodes end at the flag,
# so a large N still leaves many updates; docs/study/tuning-mc-wide) raced on 10 fresh seeds (its 3-seed race's
# winners missed the flag on report seeds: tuning-mc-wide/report_runs) gave snn NET-46's trial 12 and mlp its
# trial 14 and kept lstm's; exact values.
_MOUNTAINCAR_FAMILY = {"snn": ARSConfig(4, 2, 0.01722904225059694, 0.15046201092193862),
                       "mlp": ARSConfig(8, 8, 0.015197254244547397, 0.02116269030254322),
                       "lstm": ARSConfig(4, 2, 0.0069357994224274805, 0.1316515562780069)}

_HC_PLAN = "docs/study/tuning/HalfCheetah-v4.db (16 trials, seeds 1000-1002, mean)"
_HC_RACES = "docs/study/tuning/confirm/HalfCheetah-v4"
_HC_CONFIRM = f"confirmed on seeds 1100-1102 ({_HC_RACES}"
_HALFCHEETAH_PROVENANCE = {
    "snn": f"{_HC_PLAN}: trial 0 of NET-31, NET-46, NET-49 and NET-Rand, mean 1711 over their 12 tuning runs; "
           f"{_HC_CONFIRM}/snn.json: mean 1511 over 12 runs, the best of 5; kept when weighted by kind, "
           f"{_HC_RACES}/snn-kinds.json: 1371, the best of 5)",
    "mlp": f"{_HC_PLAN}: MLP-ARS trial 10, mean 1876; {_HC_CONFIRM}/mlp.json: mean 2359, the best of 4)",
    "lstm": f"{_HC_PLAN}: LSTM-ARS trial 1, mean 1040; {_HC_CONFIRM}/lstm.json: mean 1265, the best of 4; "
            "trial 13, the plan's best, 417)"}
_HUMANOID_PROVENANCE = {
    "snn": "docs/study/tuning/Humanoid-v4.db (16 trials, seeds 1000-1002, mean): NET-31 trial 19, mean 541; raced on "
           "seeds 1100-1102, weighted by kind (docs/study/tuning/confirm/Humanoid-v4/snn-kinds.json: 493 by kind, mean "
           "543 over 12 runs, the best of 5; the incumbent, NET-31's trial 13, 451 by kind, paired difference +51, 95% "
           "CI -8 to 111)",
    "mlp": "docs/study/tuning/Humanoid-v4.db (16 trials, seeds 1000-1002, mean): MLP-ARS trial 19, mean 532; raced on "
           "seeds 1100-1102 (docs/study/tuning/confirm/Humanoid-v4/mlp.json: mean 533 over 3 runs, the best of 5; the old "
           "default 263, paired difference +270, 95% CI 245 to 295)",
    "lstm": "docs/study/tuning/Humanoid-v4.db (16 trials, seeds 1000-1002, mean): LSTM-ARS trial 1 (the snn default, "
            "enqueued), mean 551; raced on seeds 1100-1102 (docs/study/tuning/confirm/Humanoid-v4/lstm.json: mean 513 "
            "over 3 runs, the best of 4; the old default 432, paired difference +81, 95% CI -91 to 253)"}
_MC_LEARNER = ("experiments/learner/results/tune.db, *-MountainCarContinuous-v0-300000-mc trial 0 (enqueued; the "
               "tuned winners scored lower on seeds 0-9, findings.md)")
_MC_PLAN = "docs/study/tuning/MountainCarContinuous-v0.db (16 trials, seeds 1000-1002, mean)"
_MC_CONFIRM = "confirmed on seeds 1100-1102 (docs/study/tuning/confirm/MountainCarContinuous-v0"
_MC_WIDE_PLAN = "docs/study/tuning-mc-wide/MountainCarContinuous-v0.db (16 trials, seeds 1000-1002, mean, N 2-16)"
_MC_WIDE_RACES = "docs/study/tuning-mc-wide/confirm/MountainCarContinuous-v0"
_MC_WIDE_RACE = f"raced on seeds 1110-1119 ({_MC_WIDE_RACES}"
_MOUNTAINCAR_PROVENANCE = {
    "default": _MC_LEARNER,
    "snn": f"{_MC_WIDE_PLAN}: NET-46 trial 12, mean 97.37; {_MC_WIDE_RACE}/snn.json: mean 90.80 over 40 runs, the "
           f"best of 5; the old default 86.36; kept when weighted by kind, {_MC_WIDE_RACES}/snn-kinds.json: "
           "90.28, the best of 5)",
    "mlp": f"{_MC_WIDE_PLAN}: MLP-ARS trial 14, mean 97.70; {_MC_WIDE_RACE}/mlp.json: mean 97.87, the best of 5; "
           "the old default 96.85)",
    "lstm": f"{_MC_PLAN}: LSTM-ARS trial 13, mean 98.30; {_MC_CONFIRM}/lstm.json: mean 98.36, the best of 5; "
            f"the old default 95.77); kept when {_MC_WIDE_RACE}/lstm.json: mean 98.28, the best of 5)"}

#: the study row that tunes each policy family's default (brain_topokit.study.tuning)
_STUDY_ROW = {"snn": "NET-46", "mlp": "MLP-ARS", "lstm": "LSTM-ARS", "linear": "Linear-ARS"}

TASKS = {t.name: t for t in (
    Task("MountainCarContinuous-v0", "MountainCarContinuous-v0", _MOUNTAINCAR, max_episode_steps=999,
         family_ars=_MOUNTAINCAR_FAMILY, provenance=_MOUNTAINCAR_PROVENANCE),
    Task("HalfCheetah-v5", "HalfCheetah-v5", _HALFCHEETAH, family_ars=_HALFCHEETAH_FAMILY,
         provenance=_HALFCHEETAH_PROVENANCE),
    Task("HalfCheetah-v4", "HalfCheetah-v4", _HALFCHEETAH, family_ars=_HALFCHEETAH_FAMILY,
         provenance=_HALFCHEETAH_PROVENANCE),
    Task("Humanoid-v5", "Humanoid-v5", _HUMANOID, family_ars=_HUMANOID_FAMILY, provenance=_HUMANOID_PROVENANCE),
    Task("Humanoid-v4", "Humanoid-v4", _HUMANOID, family_ars=_HUMANOID_FAMILY, provenance=_HUMANOID_PROVENANCE),
    Task("HumanoidStandup-v5", "HumanoidStandup-v5", _STANDUP),
    Task("HumanoidStandup-v4", "HumanoidStandup-v4", _STANDUP),
)}


def get_task(task: str | Task) -> Task:
    """Look up a task by name (case-insensitive).

    Parameters
    ----------
    task : str or Task
        A name of :data:`TASKS`, in any case, or a :class:`Task` (returned as it is).

    Returns
    -------
    Task
        The task.

    Raises
    ------
    topokit.errors.UnknownNameError
        A name that is not in :data:`TASKS` (the message names the closest ones).

    Examples
    --------
    >>> from snn import TASKS, get_task
    >>> list(TASKS)
    ['MountainCarContinuous-v0', 'HalfCheetah-v5', 'HalfCheetah-v4', 'Humanoid-v5', 'Humanoid-v4',
     'HumanoidStandup-v5', 'HumanoidStandup-v4']
    >>> get_task("halfcheetah-v5").name
    'HalfCheetah-v5'
    >>> get_task("CartPole-v1")
    Traceback (most recent call last):
    ...
    topokit.errors.UnknownNameError: unknown task 'CartPole-v1' (7 tasks are known)
    """
    if isinstance(task, Task):
        return task
    by_lower = {k.lower(): v for k, v in TASKS.items()}
    if str(task).lower() not in by_lower:
        raise UnknownNameError("task", task, TASKS)
    return by_lower[str(task).lower()]
