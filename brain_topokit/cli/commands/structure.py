"""``topokit structure --out DIR``: structure -> reward on the shipped connectome
(:mod:`brain_topokit.structure`): score every default ``topokit select`` candidate, NET-31/46/49 and
a degree-preserving null of each on short budgets, and regress the final reward on each topology's
motif credible frequencies, density, E/I ratio, size, input/motor counts and input -> motor paths.
Resumable on any machine: ``DIR/rewards.csv`` holds every finished job.

    topokit structure --tasks MountainCarContinuous-v0 HalfCheetah-v4 --seeds 2 --steps 50000 --out docs/structure
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

from brain_topokit.cli.training import add_ars_arguments, add_execution_arguments, add_protocol_arguments

HELP = "does structure predict reward? score many topologies and fit reward on motifs, density, paths"


def register(subparsers) -> None:
    p = subparsers.add_parser("structure", help=HELP, description=__doc__,
                              formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("--tasks", nargs="+", default=["MountainCarContinuous-v0"], help="gymnasium tasks")
    p.add_argument("--seeds", type=int, default=2, help="seeds per topology and task (default 2)")
    p.add_argument("--select-top", type=int, default=None, help="only the first K select candidates (default all)")
    p.add_argument("--nulls", type=int, default=1, help="degree-preserving nulls per topology (default 1)")
    p.add_argument("--permutations", type=int, default=2000, help="permutation draws per feature (default 2000)")
    p.add_argument("--report-only", action="store_true", help="do not train: refit and rewrite the report")
    add_protocol_arguments(p, steps=50_000)
    add_ars_arguments(p)
    add_execution_arguments(p)
    p.add_argument("--out", type=Path, required=True, help="output folder (rewards.csv, features.csv, fit.csv, report.md)")
    p.set_defaults(run=run)


def run(args) -> int:
    from brain_topokit import folder_settings, structure
    from brain_topokit.cli.checks import at_least, output_folder
    from brain_topokit.cli.training import ars_config, ars_overrides, check_training_arguments, protocol

    check_training_arguments(args)
    at_least("--seeds", args.seeds, 1)
    at_least("--permutations", args.permutations, 1)
    at_least("--nulls", args.nulls, 0)
    if args.select_top is not None:
        at_least("--select-top", args.select_top, 1)
    output_folder(args.out)
    command = "topokit " + " ".join(sys.argv[1:]) if sys.argv[1:2] == ["structure"] else ""
    if not args.report_only:
        folder_settings.check_same_settings(args.out, {**structure.settings(
            args.tasks, seeds=args.seeds, protocol=protocol(args), ars_overrides=ars_overrides(args),
            nulls=args.nulls, select_top=args.select_top), "commands": [command] if command else []})
        topologies = structure.shipped_topologies(args.select_top, args.nulls)
        for task in args.tasks:
            structure.run(topologies, [task], args.out, seeds=args.seeds, protocol=protocol(args),
                          ars=ars_config(args), jobs=args.jobs, workers=args.workers, backend=args.backend,
                          progress=not args.quiet, **({"cache_dir": args.cache} if args.cache else {}))
    print(f"report: {structure.write_report(args.out, permutations=args.permutations, command=command)}")
    return 0
