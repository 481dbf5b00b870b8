"""The one way every command that takes a graph reads it: a file (``GRAPH``, with ``--roles`` and
``--undirected``) or the shipped Oh 2014 connectome (``--hemisphere``, ``--edge-rule``, ``--alpha``,
``--min-weight``). Used by ``cluster``, ``motifs``, ``select`` and ``pipeline``."""

from __future__ import annotations

import argparse
import csv
from pathlib import Path


def add_graph_arguments(p: argparse.ArgumentParser, container=None) -> None:
    """``GRAPH`` (into ``container``, e.g. a mutually exclusive group, when given) and the flags that
    say how to read it or which shipped connectome to use instead."""
    from atlas.connectome import EDGE_RULES, HEMISPHERES

    (container or p).add_argument(
        "graph", nargs="?", metavar="GRAPH",
        help="matrix CSV, edge-list CSV (source,target[,weight]) or GraphML (node attribute 'role' for roles); "
        "default: the shipped Oh 2014 connectome")
    g = p.add_argument_group("reading GRAPH")
    g.add_argument("--roles", type=Path, help="CSV with columns node,role (sensory/memory/motor/other) for GRAPH's nodes")
    g.add_argument("--undirected", action="store_true", help="GRAPH is undirected: every edge counts both ways")
    c = p.add_argument_group("the shipped connectome (without GRAPH)")
    c.add_argument("--hemisphere", choices=HEMISPHERES, default="ipsi", help="default ipsi")
    c.add_argument("--edge-rule", choices=EDGE_RULES, default="nonzero",
                   help="which cells are edges: nonzero (default, as Wang et al. 2024), pvalue (p < --alpha, "
                   "as Oh et al. 2014) or weight (strength >= --min-weight)")
    c.add_argument("--alpha", type=float, default=0.05, help="p-value threshold of --edge-rule pvalue (default 0.05)")
    c.add_argument("--min-weight", type=float, default=None, help="strength threshold of --edge-rule weight")


def uses_shipped_connectome(args) -> bool:
    return args.graph is None


def shipped_connectome(args):
    """The :class:`atlas.Connectome` the flags name."""
    import atlas

    return atlas.load_connectome(args.hemisphere, args.edge_rule, alpha=args.alpha, min_weight=args.min_weight)


def load_graph(args):
    """The :class:`topokit.Graph` of the arguments of :func:`add_graph_arguments`."""
    from topokit.errors import GraphFormatError

    if uses_shipped_connectome(args):
        if args.roles is not None or args.undirected:
            raise GraphFormatError("--roles and --undirected describe a GRAPH file; the shipped connectome has its "
                                   "own roles and is directed (give GRAPH, or drop those flags)")
        return shipped_connectome(args).graph
    from topokit.io import read_graph

    graph = read_graph(args.graph, directed=not args.undirected)
    if args.roles is None:
        return graph
    roles = read_roles(args.roles)
    unknown = [n for n in roles if n not in graph._index]
    missing = [n for n in graph.nodes if n not in roles]
    if unknown or missing:
        raise GraphFormatError(f"--roles {args.roles} does not match GRAPH's nodes: "
                               + "; ".join(f"{len(x)} {what}, e.g. {x[:3]}" for x, what in
                                           ((unknown, "not in GRAPH"), (missing, "without a role")) if x))
    return graph.with_roles(roles)


def read_roles(path: Path) -> dict[str, str]:
    """``{node: role}`` from a CSV with the columns ``node`` and ``role`` (``--roles``)."""
    from topokit.errors import GraphFormatError

    if not path.is_file():
        raise GraphFormatError(f"no such roles file: {path} (--roles)")
    try:
        with path.open(newline="", encoding="utf-8-sig") as fh:
            rows = list(csv.DictReader(fh))
    except (UnicodeDecodeError, csv.Error) as exc:
        raise GraphFormatError(f"--roles {path} is not a UTF-8 CSV ({exc})") from None
    if not rows or not {"node", "role"} <= set(rows[0]):
        raise GraphFormatError(f"{path}: --roles needs a CSV with a header naming the columns 'node' and 'role'")
    return {(r["node"] or "").strip(): (r["role"] or "").strip() for r in rows}
