"""``topokit motifs``: 3-node motif profile(s) against null graphs -> CSV + PNG (Wang et al. 2024, Figure 3G-I).

    topokit motifs --preset NET-31 NET-46 NET-49 --out results/motifs     # the paper's three, side by side
    topokit motifs my_graph.csv --nulls 1000 --null-model degree --out motifs
    topokit motifs --regions MOs MOp SSp-bfd VISp CP --null-model degree_reciprocal --out motifs
    topokit motifs --out motifs                                             # the whole shipped connectome

Self-loops and weights are ignored; P = share of nulls with a count >= the observed one.
"""

from __future__ import annotations

import argparse
import re
import sys

from topokit.files import write_atomic

from brain_topokit.cli.graphs import add_graph_arguments, load_graph, shipped_connectome, uses_shipped_connectome

HELP = "3-node motif counts, z-scores, P and credible frequencies vs null graphs"


def register(subparsers) -> None:
    from topokit.motifs.profile import P_CONVENTIONS, STATISTICS
    from topokit.nulls import NULL_MODELS

    p = subparsers.add_parser("motifs", help=HELP,
                              description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    src = p.add_mutually_exclusive_group()
    add_graph_arguments(p, container=src)
    src.add_argument("--preset", nargs="+", metavar="NAME", help="the paper's networks: NET-31 NET-46 NET-49 (or all)")
    src.add_argument("--regions", nargs="+", metavar="ACRONYM",
                     help="node-induced subgraph of the shipped connectome on these regions")
    p.add_argument("--nulls", type=int, default=1000, help="number of null graphs (default 1000)")
    p.add_argument("--null-model", default="erdos_renyi", choices=NULL_MODELS,
                   help="erdos_renyi (the paper's: same nodes and edges), degree (in/out degrees), "
                   "degree_reciprocal (also reciprocal pairs)")
    p.add_argument("--swaps-per-edge", type=float, default=10,
                   help="fewest switch proposals per edge and null (default 10)")
    p.add_argument("--accepted-per-edge", type=float, default=5,
                   help="mixing criterion: switch until every null has this many accepted switches per edge of "
                   "each kind (default 5)")
    p.add_argument("--p-convention", default="fraction", choices=P_CONVENTIONS,
                   help="fraction: #(null >= observed)/nulls (the paper's); plus_one: (#+1)/(nulls+1)")
    p.add_argument("--plot", default="credible_frequency", choices=STATISTICS, help="statistic to draw")
    p.add_argument("--seed", type=int, default=0)
    p.add_argument("--out", required=True, help="output folder")
    p.set_defaults(run=run)


def graphs_from(args) -> list:
    """The graphs named by the arguments (file, presets, regions or the whole connectome)."""
    if not uses_shipped_connectome(args) or not (args.preset or args.regions):
        return [load_graph(args)]
    connectome = shipped_connectome(args)
    if args.preset:
        from atlas import presets

        names = presets.PRESETS if [n.lower() for n in args.preset] == ["all"] else args.preset
        return [presets.preset(name, connectome.graph).to_graph() for name in names]
    from dataclasses import replace

    sub = connectome.subgraph(args.regions).graph
    return [replace(sub, name=f"{len(args.regions)} regions")]


def slug(name: str) -> str:
    return re.sub(r"[^A-Za-z0-9._-]+", "_", name).strip("_") or "graph"


def run(args) -> int:
    from topokit.motifs.profile import compare_profiles, motif_profile

    from brain_topokit.cli.checks import output_folder

    out = output_folder(args.out)
    profiles = []
    for graph in graphs_from(args):
        print(f"{graph!r}: {args.nulls} {args.null_model} nulls", file=sys.stderr)
        profile = motif_profile(graph, args.nulls, args.null_model, swaps_per_edge=args.swaps_per_edge,
                                accepted_per_edge=args.accepted_per_edge,
                                seed=args.seed, p_convention=args.p_convention, progress=True)
        frame = profile.to_frame()
        path = out / f"motifs_{slug(graph.name)}.csv"
        write_atomic(path, frame.to_csv)
        print(f"\n{graph.name}  (wrote {path}; mixing: {profile.mixing.criterion}, "
              f"{'met' if profile.mixing.met else 'NOT met'})")
        print(frame.to_string(float_format=lambda v: f"{v:.4g}"))
        profiles.append(profile)
    if len(profiles) > 1:
        comparison = compare_profiles(profiles, what=args.plot)
        write_atomic(out / "motifs_comparison.csv", comparison.to_frame().to_csv)
        ax = comparison.plot()
    else:
        ax = profiles[0].plot(what=args.plot)
    png = out / "motifs.png"
    write_atomic(png, lambda tmp: ax.figure.savefig(tmp, format="png", dpi=150, bbox_inches="tight"))
    print(f"\nwrote {png}", file=sys.stderr)
    return 0
