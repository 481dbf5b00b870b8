"""``topokit variance --out DIR``: how much does topology matter? (:mod:`brain_topokit.families`)

Trains three families of topologies with the same seeds: ``brain`` (every default ``topokit select``
candidate of the shipped connectome and NET-31/46/49, or ``--brain GRAPH ...``), ``degree`` (one
degree-preserving rewiring of each) and ``uniform`` (one uniform NET-Rand draw of each), at the paper's
300k steps with a lighter evaluation during training (2 episodes every 50k) and a final evaluation of
10 noise-free episodes (the job's reward). Every finished job is a small record in
``DIR/jobs/<task>/<topology>/`` (commit them): the same command resumes on any machine. Then writes
``DIR/rewards.csv`` (task, topology, family, seed, reward), ``DIR/variance.json`` (variance components
per task: reward ~ family + (1 | topology), REML), ``DIR/features.csv`` and ``DIR/fit.csv`` (the
structure -> reward regression of ``topokit structure`` on these jobs), ``DIR/report.md`` and
``DIR/profiles.png``.

A new command rather than ``topokit structure --design``: its folder has another contract (records per
job, a rewards table with families, a final evaluation apart from the training schedule), and one flag
switching between two contracts would make a folder's meaning depend on how it was made.

The issue's run (about 38 core-hours at NET-46's measured wall time per job; the README's "How much does
topology matter?"):

    topokit variance --tasks MountainCarContinuous-v0 HalfCheetah-v4 --seeds 3 --jobs 16 --out docs/variance
    topokit variance --tasks Humanoid-v4 --select-top 37 --seeds 3 --jobs 16 --out docs/variance
    topokit variance --out docs/variance --report-only
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

from brain_topokit.cli.training import add_ars_arguments, add_execution_arguments, add_protocol_arguments

HELP = "how much does topology matter? brain vs degree-preserving vs uniform topologies, variance components"


def register(subparsers) -> None:
    p = subparsers.add_parser("variance", help=HELP, description=__doc__,
                              formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("--tasks", nargs="+", default=["MountainCarContinuous-v0", "HalfCheetah-v4"],
                   help="gymnasium tasks (default MountainCarContinuous-v0 HalfCheetah-v4)")
    p.add_argument("--seeds", type=int, default=3, help="seeds per topology, the same for all (default 3)")
    p.add_argument("--select-top", type=int, default=None, help="only the first K select candidates (default all)")
    p.add_argument("--brain", nargs="+", default=None, metavar="GRAPH",
                   help="these brain topologies instead (presets net31 net46 net49, LayeredGraph files, select folders)")
    p.add_argument("--final-episodes", type=int, default=10,
                   help="noise-free episodes of the final evaluation, whose mean is the reward (default 10)")
    p.add_argument("--max-episode-steps", type=int, default=1000, help="episode length cap (default 1000)")
    p.add_argument("--draws", type=int, default=300, help="bootstrap draws of the variance intervals (default 300)")
    p.add_argument("--report-only", action="store_true", help="train nothing: rewrite the report from DIR/jobs")
    p.add_argument("--dry-run", action="store_true",
                   help="train nothing, write nothing: say how many jobs are done and what the rest cost in core-hours")
    add_protocol_arguments(p, steps=300_000, eval_every=50_000, eval_episodes=2)
    add_ars_arguments(p)
    add_execution_arguments(p, cache_default="DIR/cache")
    p.add_argument("--out", type=Path, required=True, help="output folder (jobs/, rewards.csv, variance.json, report.md)")
    p.set_defaults(run=run)


def _brain(args) -> dict:
    """The brain family's topologies, every one a LayeredGraph."""
    from topokit.errors import ConstraintError
    from topokit.layered import LayeredGraph

    from brain_topokit import families
    from brain_topokit.topologies import resolve_many

    if args.brain is None:
        return families.brain_topologies(args.select_top)
    if args.select_top is not None:
        raise ConstraintError("--select-top picks select candidates; --brain gives the topologies instead: give one")
    found = resolve_many(args.brain)
    baselines = [n for n, g in found.items() if not isinstance(g, LayeredGraph)]
    if baselines:
        raise ConstraintError(f"--brain {baselines[0]} is a baseline, not a topology; give presets, LayeredGraph files "
                              "or select folders")
    return found


def run(args) -> int:
    from dataclasses import replace

    from brain_topokit import families, folder_settings, structure
    from brain_topokit.cli.checks import at_least, output_folder
    from brain_topokit.cli.training import ars_overrides, check_training_arguments, protocol
    from brain_topokit.study.run import records_line
    from snn.tasks import get_task

    check_training_arguments(args)
    at_least("--seeds", args.seeds, 2)  # one seed per topology confounds topology and seed variance
    for flag in ("--final-episodes", "--max-episode-steps", "--select-top"):
        if getattr(args, flag[2:].replace("-", "_")) is not None:
            at_least(flag, getattr(args, flag[2:].replace("-", "_")), 1)
    at_least("--draws", args.draws, 20)
    tasks = tuple(dict.fromkeys(get_task(t).name for t in args.tasks))
    output_folder(args.out, create=not args.dry_run)
    if args.dry_run or not args.report_only:
        command = "topokit " + " ".join(sys.argv[1:]) if sys.argv[1:2] == ["variance"] else ""
        design = families.FamilyDesign(families.family_topologies(_brain(args)), tasks, tuple(range(args.seeds)),
                                       replace(protocol(args), max_episode_steps=args.max_episode_steps),
                                       args.final_episodes, tuple(sorted(ars_overrides(args).items())))
        folder_settings.check_same_flags(args.out, {**design.settings(), "commands": [command] if command else []},
                                         record=not args.dry_run)
        if not args.dry_run:
            structure.feature_table({n: g for n, (_, g) in design.topologies.items()}, args.out / "features.csv")
        state = families.design_state(design, args.out)
        left = [job for job, _, _ in state.pending]
        hours = families.core_hours(left, families.measured_seconds_per_job(state.done))
        print(f"{len(design.topologies)} topologies x {len(tasks)} tasks x {args.seeds} seeds = {state.total} jobs, "
              + records_line(state.current, len(state.stale), len(left), hours,
                             "per task, the median wall time of the finished jobs in --out, else NET-46's"))
        if args.dry_run:
            return 0
        done = families.run_design(design, args.out, state=state, jobs=args.jobs, workers=args.workers,
                                   backend=args.backend, cache_dir=args.cache, progress=not args.quiet)
        print(f"{done['trained']} jobs trained now, {done['done']} of {len(design.jobs())} done"
              + (f"; {len(done['failed'])} failed (rerun to retry): {done['failed'][0]}" if done["failed"] else ""))
    print(f"report: {families.write_report(args.out, draws=args.draws)}")
    return 0
