"""``topokit search GRAPH... --task --budget --confidence --out``: race candidate topologies by reward
(:mod:`brain_topokit.search`): each round gives its seeds to the leader and its closest rivals (OCBA;
one seed order shared by all), candidates significantly below the leader go, and it stops when the leader is separated from every
other candidate or the budget is spent. Resumable: every job is cached.

    topokit select --out cands && topokit search cands net46 netrand --nulls 1 --task MountainCarContinuous-v0 \\
        --budget 20000000 --steps 100000 --out results/search
"""

from __future__ import annotations

import argparse
from pathlib import Path

from brain_topokit.cli.training import (
    add_ars_arguments,
    add_execution_arguments,
    add_protocol_arguments,
    ars_config,
    check_training_arguments,
    protocol,
)
from brain_topokit.topologies import PRESET_NAMES, resolve_many

HELP = "race candidate topologies by RL reward; say with stated confidence which one wins"


def register(subparsers) -> None:
    from topokit.nulls import NULL_MODELS

    p = subparsers.add_parser("search", help=HELP, description=__doc__,
                              formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("graphs", nargs="+", metavar="GRAPH",
                   help=f"a `topokit select` folder, a preset ({', '.join(PRESET_NAMES)}), a baseline (linear, mlp, "
                   "lstm) or a LayeredGraph .json/.graphml")
    p.add_argument("--task", default="MountainCarContinuous-v0", help="gymnasium task (default MountainCarContinuous-v0)")
    p.add_argument("--budget", type=int, required=True, help="total training environment steps of the race")
    p.add_argument("--confidence", type=float, default=0.95, help="confidence of the decision, in (0, 1) (default 0.95)")
    p.add_argument("--min-seeds", type=int, default=2, help="seeds per candidate in the first round (default 2)")
    p.add_argument("--nulls", type=int, default=0, help="race each topology also against K degree-preserving "
                   "NET-Rand rewirings of itself (default 0)")
    p.add_argument("--null-model", default="degree", choices=NULL_MODELS,
                   help="the rewiring of --nulls (default degree: in/out degrees kept; see topokit.nulls)")
    p.add_argument("--netrand-seed", type=int, default=0, help="seed of the `netrand` preset (default 0)")
    add_protocol_arguments(p, steps=100_000)
    add_ars_arguments(p)
    add_execution_arguments(p, cache_default="OUT/cache")
    p.add_argument("--out", type=Path, required=True, help="output folder (ranking.csv, decision.json, report.md, ...)")
    p.set_defaults(run=run)


def run(args) -> int:
    from topokit.validation import check_number

    from brain_topokit.cli.checks import at_least, output_folder
    from brain_topokit.search import run_search, with_nulls

    check_training_arguments(args)
    at_least("--nulls", args.nulls, 0)
    at_least("--budget", args.budget, 1)
    check_number("--confidence", args.confidence, low=0, high=1, low_inclusive=False, high_inclusive=False)
    output_folder(args.out)
    candidates = with_nulls(resolve_many(args.graphs, args.netrand_seed), args.nulls, args.null_model)
    result = run_search(candidates, args.task, args.out, budget=args.budget, confidence=args.confidence,
                        min_seeds=args.min_seeds, protocol=protocol(args), ars=ars_config(args),
                        jobs=args.jobs, workers=args.workers, backend=args.backend, progress=not args.quiet,
                        **({"cache_dir": args.cache} if args.cache else {}))
    d = result.decision()
    print(result.ranking().to_string(index=False, float_format=lambda x: f"{x:.2f}"))
    print(f"\nwinner {d['winner']} ({'separated' if d['separated'] else 'not separated'} at {d['confidence']:.0%}); "
          f"{d['env_steps_total']:,} training steps; report: {args.out / 'report.md'}")
    return 0
