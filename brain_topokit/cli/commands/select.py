"""``topokit select``: candidate topologies by link communities and stated rules -> a candidates folder.

    topokit select --out results/select                      # the shipped connectome, paper rules
    topokit select my_graph.graphml --roles roles.csv --n-nodes 10 40 --heights 0.7 0.8 --out cands
"""

from __future__ import annotations

import argparse
import sys

from brain_topokit.cli.graphs import add_graph_arguments, load_graph, uses_shipped_connectome

HELP = "candidate topologies from link communities by stated rules"


def add_selection_arguments(p: argparse.ArgumentParser) -> None:
    from topokit.layered import SIGN_RULES
    from topokit.linkcomm.communities import SETTINGS
    from topokit.linkcomm.dendrogram import LINKAGES
    from topokit.linkcomm.links import MODES
    from topokit.linkcomm.similarity import DIAGONALS
    from topokit.selection import DEFAULT_HEIGHTS, RANKINGS, Rules

    g = p.add_argument_group("link communities")
    g.add_argument("--heights", type=float, nargs="+", default=list(DEFAULT_HEIGHTS), help="cut heights to scan")
    g.add_argument("--settings", default="wang2024", choices=SETTINGS, help="named link-community settings (default wang2024: "
                   "single linkage, linkcomm mode, diagonal one); the options below override it")
    g.add_argument("--linkage", choices=LINKAGES)
    g.add_argument("--mode", choices=MODES)
    g.add_argument("--diagonal", choices=DIAGONALS)
    r = p.add_argument_group("rules (paper defaults, topokit.selection.Rules)")
    paper = Rules()
    r.add_argument("--n-nodes", type=float, nargs=2, default=paper.n_nodes, metavar=("LO", "HI"))
    r.add_argument("--connectedness", type=float, nargs=2, default=paper.connectedness, metavar=("LO", "HI"))
    r.add_argument("--min-sensory", type=int, default=paper.min_sensory)
    r.add_argument("--min-memory", type=int, default=paper.min_memory)
    r.add_argument("--min-motor", type=int, default=paper.min_motor)
    r.add_argument("--density", type=float, nargs=2, metavar=("LO", "HI"))
    r.add_argument("--ei-ratio", type=float, nargs=2, metavar=("LO", "HI"))
    p.add_argument("--rank", default="links", choices=RANKINGS, help="ranking (default links; see topokit.select)")
    p.add_argument("--top", type=int, default=10, help="keep the best N candidates (default 10)")
    p.add_argument("--sign-rule", default="edge", choices=SIGN_RULES)
    p.add_argument("--seed", type=int, default=0)


def rules_from(args) -> dict:
    return {"n_nodes": tuple(args.n_nodes), "connectedness": tuple(args.connectedness),
            "min_sensory": args.min_sensory, "min_memory": args.min_memory, "min_motor": args.min_motor,
            "density": tuple(args.density) if args.density else None,
            "ei_ratio": tuple(args.ei_ratio) if args.ei_ratio else None}


def check_selection_arguments(args) -> None:
    from brain_topokit.cli.checks import at_least, in_range

    in_range("--heights", args.heights, 0, 1)
    at_least("--top", args.top, 1)


def require_roles(graph) -> None:
    from topokit.errors import ConstraintError

    if graph.roles is None:
        raise ConstraintError("select needs node roles (sensory / memory / motor / other) and GRAPH has none; give "
                              "--roles FILE.csv (columns node,role) or a GraphML file with a node attribute 'role'")


def run_selection(args, graph, link_communities=None, progress: bool = True):
    from topokit.selection import select

    return select(graph, heights=args.heights, rules=rules_from(args), rank=args.rank, top=args.top,
                  link_communities=link_communities, settings=args.settings, linkage=args.linkage, mode=args.mode,
                  diagonal=args.diagonal, sign_rule=args.sign_rule, seed=args.seed, progress=progress)


def run(args) -> int:
    from brain_topokit.cli.checks import output_folder

    check_selection_arguments(args)
    out = output_folder(args.out)
    graph, shipped = load_graph(args), uses_shipped_connectome(args)
    require_roles(graph)
    selection = run_selection(args, graph)
    selection.save(out)
    print(selection.report_frame().to_string(index=False))
    print()
    print(selection.to_frame().head(args.top).to_string(index=False))
    if shipped:
        from atlas.presets import paper_networks

        table = selection.overlap(paper_networks())
        table.to_csv(out / "overlap_with_presets.csv", index=False)
        best = table.loc[table.groupby("reference").edge_jaccard.idxmax()]
        print("\nbest overlap with the paper's networks:")
        print(best.to_string(index=False))
    print(f"\nwrote {len(selection)} candidates to {out}", file=sys.stderr)
    return 0


def register(subparsers) -> None:
    p = subparsers.add_parser("select", help=HELP,
                              description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    add_graph_arguments(p)
    add_selection_arguments(p)
    p.add_argument("--out", required=True, help="output folder for the candidates")
    p.set_defaults(run=run)
