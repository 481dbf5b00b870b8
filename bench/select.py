"""How close topokit.select comes to the paper's NET-31/46/49, and how long it takes, for each
link-community preset and each ranking on the shipped connectome.

    python -m bench.select [--heights 0.6 0.7 0.8 0.9] [--top 10]

For each (preset, ranking): seconds for the link communities and for select, number of candidates,
and per paper network the best region and edge Jaccard over the top candidates. For each preset also
the ceiling, whatever the rules: the best region Jaccard of any link community of 15-120 regions at
any height 0.30, 0.31, ..., 0.99, and the best link-set Jaccard of any community with the authors'
720-link NET-46 (results/select.json).
"""

from __future__ import annotations

import argparse
import time

from bench._common import write_results


def ceiling(lc, refs: dict, authors_links: set) -> dict:
    """Best Jaccard any community reaches with each reference, rules ignored (see module docstring)."""
    import numpy as np

    from topokit.selection import jaccard

    names = np.asarray(lc.graph.nodes)
    src, dst = lc.links
    best = dict.fromkeys([*refs, "authors links"], 0.0)
    for h in np.round(np.arange(0.30, 0.995, 0.01), 2):
        part = lc.cut(h)
        for nodes in part.node_sets:
            if 15 <= len(nodes) <= 120:
                regions = set(names[nodes])
                for ref, ref_regions in refs.items():
                    best[ref] = max(best[ref], jaccard(regions, ref_regions))
        for k in np.flatnonzero(part.sizes >= 200):
            inside = part.labels == k
            links = set(zip(names[src[inside]], names[dst[inside]]))
            best["authors links"] = max(best["authors links"], jaccard(links, authors_links))
    return best


def main(argv=None) -> dict:
    from topokit.errors import ConstraintError
    from topokit.linkcomm import link_communities
    from topokit.selection import DEFAULT_HEIGHTS, RANKINGS, select

    import atlas
    from atlas import presets

    p = argparse.ArgumentParser(prog="python -m bench.select", description=__doc__)
    p.add_argument("--heights", type=float, nargs="+", default=list(DEFAULT_HEIGHTS))
    p.add_argument("--top", type=int, default=10)
    p.add_argument("--presets", nargs="+", default=["defaults", "ahn2010", "linkcomm", "wang2024"],
                   help="link-community presets ('defaults': single, directed, diagonal mean)")
    p.add_argument("--rank", nargs="+", default=list(RANKINGS))
    args = p.parse_args(argv)
    graph = atlas.load_connectome().graph
    refs = {name: presets.preset(name) for name in presets.PRESETS}
    refs["NET-46 (authors)"] = presets.net46(edges="authors")
    rows, ceilings = [], []
    for preset in args.presets:
        t0 = time.perf_counter()
        lc = link_communities(graph, None if preset == "defaults" else preset)
        seconds = time.perf_counter() - t0
        authors = refs["NET-46 (authors)"]
        top = ceiling(lc, {name: set(refs[name].nodes) for name in presets.PRESETS},
                      {e for e in authors.edge_set() if e[0] != e[1]})
        ceilings.append({"preset": preset, **top})
        print("ceiling", preset, {k: round(v, 3) for k, v in top.items()}, flush=True)
        for rank in args.rank:
            row = {"preset": preset, "rank": rank, "linkcomm_s": seconds, "clusters_at_0.8": lc.cut(0.8).n_clusters}
            t1 = time.perf_counter()
            try:
                sel = select(graph, heights=args.heights, link_communities=lc, top=args.top, rank=rank)
            except ConstraintError as exc:
                rows.append({**row, "select_s": time.perf_counter() - t1, "candidates": 0, "error": str(exc)})
                continue
            row.update(select_s=time.perf_counter() - t1, candidates=len(sel))
            best = sel.overlap(refs).groupby("reference", sort=False)[["region_jaccard", "edge_jaccard"]].max()
            for ref, values in best.iterrows():
                row[f"{ref} region_jaccard"] = float(values.region_jaccard)
                row[f"{ref} edge_jaccard"] = float(values.edge_jaccard)
            rows.append(row)
            print({k: round(v, 3) if isinstance(v, float) else v for k, v in row.items()}, flush=True)
    return write_results("select", {"heights": args.heights, "top": args.top, "settings": rows, "ceilings": ceilings})


if __name__ == "__main__":
    main()
