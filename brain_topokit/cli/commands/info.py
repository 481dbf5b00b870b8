"""``topokit info``: a summary of the connectome shipped in ``atlas`` (Oh et al. 2014)."""

from __future__ import annotations

HELP = "summarise the shipped Allen mouse connectome (regions, roles, edge rules, strongest links)"


def register(subparsers) -> None:
    p = subparsers.add_parser(
        "info", help=HELP,
        description="Regions per division and role, edges and density under each edge rule "
        "(all non-zero cells as Wang et al. 2024; p < alpha as Oh et al. 2014; weight thresholds) for the "
        "ipsi- and contralateral matrices, and the strongest connections.")
    p.add_argument("--alpha", type=float, default=0.05, help="p-value threshold of the p-value rule (default 0.05)")
    p.add_argument("--min-weight", type=float, nargs="+", default=[0.01, 0.1, 1.0], metavar="W",
                   help="strength thresholds of the weight rule (default 0.01 0.1 1)")
    p.add_argument("--top", type=int, default=10, help="how many strongest connections to list (default 10)")
    p.add_argument("--self-loops", action="store_true",
                   help="count self-loops (injection sites) among the strongest connections")
    p.add_argument("--json", action="store_true", help="print the summary as JSON")
    p.set_defaults(run=run)


def run(args) -> int:
    from atlas.summary import summarize

    summary = summarize(alpha=args.alpha, min_weights=args.min_weight, top=args.top, self_loops=args.self_loops)
    print(summary.to_json() if args.json else summary.to_text())
    return 0
