"""The training flags that ``score``, ``search`` and ``study`` share, declared once: the ARS setting
(``--directions``, ``--top-directions``, ``--step-size``, ``--noise``: each task's default unless
given), the protocol (``--steps``, ``--eval-every``, ``--eval-episodes``) and where jobs run
(``--jobs``, ``--workers``, ``--backend``)."""

from __future__ import annotations

import argparse

ARS_FLAGS = {"directions": "n_directions", "top_directions": "top_directions", "step_size": "step_size",
             "noise": "noise"}


def add_ars_arguments(p: argparse.ArgumentParser) -> None:
    g = p.add_argument_group("ARS (default: the task's setting in snn.tasks)")
    g.add_argument("--directions", type=int, default=None, help="directions N per update")
    g.add_argument("--top-directions", type=int, default=None, help="best directions b used in an update")
    g.add_argument("--step-size", type=float, default=None, help="step size alpha")
    g.add_argument("--noise", type=float, default=None, help="exploration noise nu")


def ars_overrides(args) -> dict:
    """``{ARSConfig field: value}`` of the ARS flags that were given."""
    return {field: getattr(args, flag) for flag, field in ARS_FLAGS.items() if getattr(args, flag) is not None}


def ars_config(args):
    """What :func:`snn.score` takes as ``ars``: the given flags as overrides of each entry's family
    default (:meth:`snn.tasks.Task.ars_for`), or None (the defaults) when none is given."""
    return ars_overrides(args) or None


def add_network_arguments(p: argparse.ArgumentParser) -> None:
    """What ``score`` and ``train`` both take: ``--task``, ``--optimizer`` and the SNN options
    (``--train``, ``--unfolds``, ``--netrand-seed``, ``--motor-population``; read back by :func:`snn_options`
    and :func:`motor_population`)."""
    p.add_argument("--task", default="MountainCarContinuous-v0", help="gymnasium task (default MountainCarContinuous-v0)")
    p.add_argument("--optimizer", default="ars", choices=("ars", "hillclimb"), help="ARS V2-t or the authors' hill-climber")
    p.add_argument("--train", nargs="+", default=[], choices=("leak", "sigma", "mu"),
                   help="also train these SNN neuron/synapse parameters (default: weights and projections only)")
    p.add_argument("--unfolds", type=int, default=6, help="ODE unfolds per environment step (default 6)")
    p.add_argument("--netrand-seed", type=int, default=0, help="seed of the NET-Rand topology (default 0)")
    p.add_argument("--motor-population", type=int, default=1, metavar="K",
                   help="neurons per motor region (default 1, the paper's; topokit.motor_populations, beyond the paper)")


def motor_population(entry, args):
    """``entry`` with ``--motor-population K`` motor neurons per motor region (a graph), or as it is for K = 1."""
    from topokit.errors import ConstraintError
    from topokit.layered import LayeredGraph
    from topokit.populations import motor_populations

    from brain_topokit.cli.checks import at_least

    at_least("--motor-population", args.motor_population, 1)
    if args.motor_population == 1:
        return entry
    if not isinstance(entry, LayeredGraph):
        raise ConstraintError(f"--motor-population gives a spiking network's motor regions K neurons each; the "
                              f"baseline {entry!r} has no motor regions (leave the flag out for it)")
    return motor_populations(entry, args.motor_population)


def snn_options(args) -> dict:
    """The ``snn_options`` of :func:`snn.score` from :func:`add_network_arguments`' flags."""
    return {"train": tuple(args.train), "unfolds": args.unfolds}


def add_protocol_arguments(p: argparse.ArgumentParser, steps: int = 300_000, eval_every: int = 10_000,
                           eval_episodes: int = 10) -> None:
    g = p.add_argument_group("protocol (default: the paper's)")
    g.add_argument("--steps", type=int, default=steps, help=f"training environment steps per job (default {steps:,})")
    g.add_argument("--eval-every", type=int, default=eval_every,
                   help=f"evaluate every this many steps (default {eval_every:,})")
    g.add_argument("--eval-episodes", type=int, default=eval_episodes,
                   help=f"noise-free episodes per evaluation (default {eval_episodes})")


def protocol(args):
    from snn.tasks import Protocol

    return Protocol(steps=args.steps, eval_every=min(args.eval_every, args.steps), eval_episodes=args.eval_episodes)


def add_execution_arguments(p: argparse.ArgumentParser, cache_default: str = "$SNN_CACHE or ~/.cache/topokit/score") -> None:
    """``--jobs``, ``--workers``, ``--backend``, the job cache ``--cache`` and ``--quiet``."""
    from pathlib import Path

    from snn.jobs import JOB_BACKENDS

    g = p.add_argument_group("where jobs run")
    g.add_argument("--jobs", type=int, default=1, help="training jobs in parallel processes (default 1; processes backend)")
    g.add_argument("--workers", type=int, default=1, help="rollout processes per job (default 1)")
    g.add_argument("--backend", default="processes", choices=JOB_BACKENDS,
                   help="this machine's processes (default) or Ray tasks, whole jobs each (the cluster of RAY_ADDRESS, "
                   "RAY_ADDRESS=auto for `ray start --head` here, else a new local Ray on 127.0.0.1)")
    g.add_argument("--cache", type=Path, default=None, help=f"job cache folder (default {cache_default})")
    g.add_argument("--quiet", action="store_true", help="no progress bars")


def check_ars_arguments(args) -> None:
    """The ARS flags that were given: ``--directions`` and ``--top-directions`` >= 1 (b <= N when both
    are given), ``--step-size`` and ``--noise`` finite and > 0: checked before any job starts."""
    from brain_topokit.cli.checks import at_least, positive

    for flag in ("--directions", "--top-directions"):
        if getattr(args, flag[2:].replace("-", "_")) is not None:
            at_least(flag, getattr(args, flag[2:].replace("-", "_")), 1)
    if args.directions is not None and args.top_directions is not None and args.top_directions > args.directions:
        from topokit.errors import ConstraintError

        raise ConstraintError(f"--top-directions ({args.top_directions}) must be at most --directions ({args.directions})")
    for flag in ("--step-size", "--noise"):
        if getattr(args, flag[2:].replace("-", "_")) is not None:
            positive(flag, getattr(args, flag[2:].replace("-", "_")))


def check_training_arguments(args) -> None:
    """The shared counts (``--steps``, ``--eval-every``, ``--eval-episodes``, ``--jobs``, ``--workers``)
    are >= 1, the ARS flags valid (:func:`check_ars_arguments`) and ``--cache``, when given, is a
    writable folder: checked before any work starts."""
    from brain_topokit.cli.checks import at_least, output_folder

    for flag in ("--steps", "--eval-every", "--eval-episodes", "--jobs", "--workers"):
        at_least(flag, getattr(args, flag[2:].replace("-", "_")), 1)
    if hasattr(args, "directions"):
        check_ars_arguments(args)
    if getattr(args, "cache", None) is not None:
        output_folder(args.cache, "--cache")
