"""``topokit cluster``: link communities of the shipped connectome or a graph file (Ahn et al. 2010;
Wang et al. 2024 Sections 3.2-3.3, Figure 2), written as CSV tables and PNG plots."""

from __future__ import annotations

import json
import sys
from pathlib import Path

from topokit.files import write_atomic

from brain_topokit.cli.graphs import add_graph_arguments, load_graph

HELP = "link communities: dendrogram, partition density, cuts, connectedness (CSV + PNG)"

AUTO_PROGRESS_LINKS = 20_000
MATRIX_CELLS = 20_000_000  # larger participation matrices are written in long format


def register(subparsers) -> None:
    from topokit.linkcomm.communities import DEFAULTS, SETTINGS, TIE_RULES
    from topokit.linkcomm.dendrogram import LINKAGES
    from topokit.linkcomm.links import COMBINE_RULES, MODES
    from topokit.linkcomm.similarity import DIAGONALS, SIMILARITIES

    p = subparsers.add_parser(
        "cluster", help=HELP,
        description="Cluster the links of a graph by Tanimoto/Jaccard similarity (Ahn et al. 2010), sweep the "
        "partition density over every height, cut the dendrogram (default: at the max-D height) and write "
        "links.csv, clusters.csv, participation.csv, density.csv, dendrogram.csv, summary.json and the "
        "paper's Figure 2 panels as PNG into --out. Without GRAPH the shipped Oh 2014 connectome is used.")
    add_graph_arguments(p)
    p.add_argument("--out", type=Path, default=Path("results/cluster"), help="output folder (default results/cluster)")
    p.add_argument("--height", type=float, default=None,
                   help="cut height, 1 - similarity (the paper: 0.8); default: the max partition density cut")
    p.add_argument("--settings", choices=sorted(SETTINGS), default=None,
                   help="named settings; 'wang2024' comes closest to the paper's 71 clusters at h=0.8")
    p.add_argument("--linkage", choices=LINKAGES, default=None, help=f"default {DEFAULTS['linkage']}")
    p.add_argument("--mode", choices=MODES, default=None, help=f"how direction is treated (default {DEFAULTS['mode']})")
    p.add_argument("--similarity", choices=SIMILARITIES, default=None, help=f"default {DEFAULTS['similarity']}")
    p.add_argument("--diagonal", choices=DIAGONALS, default=None,
                   help="a node's own entry: mean link weight (Ahn, default) or 1 (linkcomm)")
    p.add_argument("--dirweight", type=float, default=None, help="weight of opposite orientation (default 0.5)")
    p.add_argument("--combine", choices=COMBINE_RULES, default=None,
                   help="undirected mode: how a reciprocal pair's weights combine (default mean)")
    p.add_argument("--ties", choices=TIE_RULES, default=None,
                   help="max-D cut among tied levels: finest (linkcomm R, default) or coarsest (the authors' code)")
    p.add_argument("--self-loops", action="store_true", default=None, help="cluster self-loops too")
    p.add_argument("--min-links", type=int, default=2, help="smallest cluster in participation.csv and the plots (default 2)")
    p.add_argument("--no-plots", action="store_true", help="write the tables only")
    prog = p.add_mutually_exclusive_group()
    prog.add_argument("--progress", dest="progress", action="store_true", default=None, help="always show progress")
    prog.add_argument("--no-progress", dest="progress", action="store_false", help="never show progress")
    p.set_defaults(run=run)


def run(args) -> int:
    import pandas as pd

    from topokit.linkcomm import link_communities

    from brain_topokit.cli.checks import at_least, in_range, output_folder

    if args.height is not None:
        in_range("--height", args.height, 0, 1)
    at_least("--min-links", args.min_links, 1)
    out = output_folder(args.out)
    graph = load_graph(args)
    progress = args.progress if args.progress is not None else graph.n_edges > AUTO_PROGRESS_LINKS
    print(f"clustering the links of {graph!r}", file=sys.stderr)
    lc = link_communities(graph, args.settings, linkage=args.linkage, mode=args.mode, similarity=args.similarity,
                          diagonal=args.diagonal, dirweight=args.dirweight, combine=args.combine,
                          ties=args.ties, self_loops=args.self_loops, progress=progress)
    part = lc.cut(args.height)

    keep = part.nontrivial(args.min_links)
    if graph.n_nodes * len(keep) <= MATRIX_CELLS:
        participation = ("participation.csv", part.participation_frame(args.min_links))
    else:  # too big for a matrix: one row per (node, cluster) membership
        member = part.membership(keep).tocoo()
        participation = ("participation_long.csv", pd.DataFrame(
            {"node": [graph.nodes[i] for i in member.row], "cluster": keep[member.col]}))
    tables = {
        "links.csv": part.links_frame(),
        "clusters.csv": part.to_frame(),
        participation[0]: participation[1],
        "density.csv": lc.to_frame(),
        "dendrogram.csv": pd.DataFrame(lc.dendrogram, columns=["cluster_a", "cluster_b", "height", "n_links"]),
    }
    for name, frame in tables.items():
        write_atomic(out / name, lambda p, f=frame, n=name: f.to_csv(p, index=n == "participation.csv", float_format="%.10g"))
    summary = {
        "graph": repr(graph), "settings": lc.settings, "n_links": lc.n_links,
        "best_height": lc.best_height, "best_partition_density": lc.best_density,
        "cut_height": part.height, "partition_density": part.partition_density,
        "n_clusters": part.n_clusters, f"n_clusters_with_{args.min_links}_or_more_links": len(part.nontrivial(args.min_links)),
    }
    write_atomic(out / "summary.json", lambda p: p.write_text(json.dumps(summary, indent=2, default=float)))
    if not args.no_plots:
        import matplotlib.pyplot as plt

        from topokit.linkcomm import plots

        figures = {
            "dendrogram.png": plots.plot_dendrogram(lc, part.height).figure,
            "participation.png": part.plot(kind="participation", min_links=args.min_links).figure,
            "connectedness.png": part.plot(kind="connectedness", min_links=args.min_links).figure,
            "figure2.png": plots.figure2(lc, part.height, min_links=args.min_links),
        }
        for name, fig in figures.items():
            fig.tight_layout()
            write_atomic(out / name, lambda p, f=fig: f.savefig(p, dpi=120, format="png"))
            plt.close(fig)
    print(f"{part!r}; tables and plots in {out}")
    return 0
