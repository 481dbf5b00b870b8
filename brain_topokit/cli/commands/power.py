"""``topokit power PILOT.csv``: how large a run must be, from a pilot rewards table
(:func:`brain_topokit.variance.power`).

The table has the columns of ``topokit variance``'s ``rewards.csv``: task, topology, family, seed,
reward. Per task, from its REML variance components (reward ~ family + (1 | topology)), it prints the
seeds per topology (at the pilot's topologies per family) and the topologies per family (at its
seeds) for 80% power to detect the effect, the pilot's own power, and the smallest effects the pilot
rules out at 95% (a between-topology SD above its interval; a family difference outside its interval).

Effects: ``--contrast D`` (a difference between the brain family and another, in reward units: a t
test of the family means) and/or ``--sd-fraction F`` (a between-topology SD of F x the task's mean
reward: the F test of topology within family); default ``--sd-fraction 0.1``.

    topokit power docs/variance/rewards.csv --contrast 49.55 --sd-fraction 0.1
"""

from __future__ import annotations

import argparse
from pathlib import Path

HELP = "seeds and topologies a run needs for 80 percent power, from a pilot rewards table"


def register(subparsers) -> None:
    p = subparsers.add_parser("power", help=HELP, description=__doc__,
                              formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("table", type=Path, help="pilot rewards CSV (task, topology, family, seed, reward)")
    p.add_argument("--contrast", type=float, default=None, metavar="D", help="a family difference, in reward units")
    p.add_argument("--sd-fraction", type=float, default=None, metavar="F",
                   help="a between-topology SD as a fraction of the mean reward (default 0.1 when no effect is given)")
    p.add_argument("--alpha", type=float, default=0.05, help="test level (default 0.05)")
    p.add_argument("--target", type=float, default=0.8, help="power to reach (default 0.8)")
    p.add_argument("--draws", type=int, default=300, help="bootstrap draws of the pilot's intervals (default 300)")
    p.add_argument("--seed", type=int, default=0, help="seed of the bootstrap (default 0)")
    p.set_defaults(run=run)


def read_pilot(path: Path):
    """The pilot table; a missing or unreadable file is our error."""
    import pandas as pd

    from topokit.errors import ConstraintError

    if not path.is_file():
        raise ConstraintError(f"{path}: no such file; give a rewards CSV (task, topology, family, seed, reward), "
                              "e.g. the rewards.csv of `topokit variance`")
    try:
        return pd.read_csv(path)
    except (ValueError, pd.errors.ParserError, UnicodeDecodeError) as exc:  # EmptyDataError is a ValueError
        raise ConstraintError(f"{path} cannot be read as a CSV table ({exc})") from None


def _count(n: int | None, unit: str, at: str) -> str:
    """``"N <unit> (at <at>)"``, or that no number of them reaches the power."""
    return f"{'no number of' if n is None else n} {unit} (at {at})"


def run(args) -> int:
    import warnings

    from topokit.errors import ConstraintError

    from brain_topokit.cli.checks import at_least
    from brain_topokit.variance import VarianceWarning, power, variance_components

    at_least("--draws", args.draws, 20)
    at_least("--seed", args.seed, 0)
    frame = read_pilot(args.table)
    effects = [("contrast", args.contrast), ("sd_fraction", args.sd_fraction)]
    effects = [(k, v) for k, v in effects if v is not None] or [("sd_fraction", 0.1)]
    with warnings.catch_warnings():
        warnings.simplefilter("error", VarianceWarning)
        try:
            components = variance_components(frame, draws=args.draws, seed=args.seed)
            answers = {k: power(frame, components=components, alpha=args.alpha, target=args.target, **{k: v})
                       for k, v in effects}
        except VarianceWarning as exc:
            raise ConstraintError(f"{exc}; a pilot needs 2 or more topologies in every family to size a "
                                  "design per family") from None
    for task, c in components.items():
        pilot = answers[effects[0][0]][task]["pilot"]
        print(f"{task} (pilot: {c['n_topologies']} topologies, {pilot['topologies_per_family']} per family, "
              f"{pilot['seeds_per_topology']} seeds per topology; between-topology SD {c['between_topology_sd']:.4g}, "
              f"seed SD {c['seed_sd']:.4g}):")
        for kind, _ in effects:
            a = answers[kind][task]
            effect = (f"a family difference of {a['effect']['contrast']:.4g}" if kind == "contrast" else
                      f"a between-topology SD of {a['effect']['between_topology_sd']:.4g}")
            seeds = _count(a["seeds_per_topology"], "seeds per topology",
                           f"{pilot['topologies_per_family']} topologies per family")
            topologies = _count(a["topologies_per_family"], "topologies per family",
                                f"{pilot['seeds_per_topology']} seeds")
            print(f"  {effect}: {args.target:.0%} power at level {args.alpha:g} with {seeds} or {topologies}; "
                  f"the pilot's own power {a['power_of_pilot']:.3f}")
        ruled = [f"a between-topology SD above {c['between_topology_sd_ci'][1]:.4g}"]
        ruled += [f"{name} outside [{v['ci_low']:.4g}, {v['ci_high']:.4g}]" for name, v in c["contrasts"].items()]
        print(f"  the pilot rules out at 95%: {'; '.join(ruled)}")
    return 0
