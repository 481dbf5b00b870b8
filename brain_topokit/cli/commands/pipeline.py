"""``topokit pipeline --out DIR``: the main job on the shipped connectome (:mod:`brain_topokit.pipeline`):
connectome -> link communities (Figure 2) -> select (Figure 3 style candidates) -> the paper's
NET-31/46/49 and NET-Rand -> motif profiles -> RL scores (short ARS budget) -> ``DIR/report.md``."""

from __future__ import annotations

import argparse

from brain_topokit.cli.graphs import add_graph_arguments

HELP = "the main job: connectome -> link communities -> select -> motifs -> scores -> report"


def register(subparsers) -> None:
    from topokit.nulls import NULL_MODELS

    from brain_topokit.cli.commands.select import add_selection_arguments

    p = subparsers.add_parser("pipeline", help=HELP, description=__doc__,
                              formatter_class=argparse.RawDescriptionHelpFormatter)
    add_graph_arguments(p)
    add_selection_arguments(p)
    p.add_argument("--nulls", type=int, default=1000, help="null graphs per motif profile (default 1000, as the paper)")
    p.add_argument("--null-model", default="erdos_renyi", choices=NULL_MODELS, help="motif null model (default erdos_renyi: the "
                   "paper's uniform random graphs; or degree, degree_reciprocal)")
    s = p.add_argument_group("reinforcement-learning scores (short default budget; `topokit score` for the paper's)")
    s.add_argument("--score-task", default="MountainCarContinuous-v0", help="gymnasium task")
    s.add_argument("--score-steps", type=int, default=50_000, help="ARS training steps per network and seed "
                   "(default 50k; 0 skips the scores)")
    s.add_argument("--score-seeds", type=int, default=2, help="seeds per network (default 2)")
    s.add_argument("--score-eval-episodes", type=int, default=5, help="episodes per evaluation (default 5)")
    p.add_argument("--out", required=True, help="output folder for report.md and its figures")
    p.set_defaults(run=run)


def run(args) -> int:
    from brain_topokit.cli.checks import at_least, output_folder
    from brain_topokit.cli.commands.select import check_selection_arguments
    from brain_topokit.pipeline import run_pipeline

    check_selection_arguments(args)
    at_least("--score-steps", args.score_steps, 0)
    if args.score_steps > 0:  # checked now, not after the link-community stage
        from snn.tasks import get_task

        get_task(args.score_task)
        at_least("--score-seeds", args.score_seeds, 1)
        at_least("--score-eval-episodes", args.score_eval_episodes, 1)
    output_folder(args.out)
    return run_pipeline(args)
