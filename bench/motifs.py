"""Motif profiles against null graphs: ours vs the networkx and igraph routes, on one core.

Targets (issue 4): NET-46 (46 nodes, ~800 edges) 1000 degree-preserving nulls with censuses <= 1.5 s;
the whole 213-region ipsilateral connectome (16,954 non-zero cells; the 213 self-loops are ignored,
16,741 edges) 1000 nulls <= 60 s. Baselines in the same run: networkx ``directed_edge_swap`` +
``triadic_census`` per null (as many accepted swaps as ours accepted), and igraph ``rewire`` (10 x edges
trials, like ours) + igraph's C ``triad_census``; slow baselines run a few nulls and are scaled to 1000.

    python -m bench.motifs            # writes bench/results/motifs.json
    python -m bench.motifs --quick    # fewer baseline nulls
"""

from __future__ import annotations

import os

for _var in ("OPENBLAS_NUM_THREADS", "OMP_NUM_THREADS", "MKL_NUM_THREADS"):
    os.environ.setdefault(_var, "1")  # one core; effective when this module is imported before numpy

import argparse
import time

import numpy as np

from bench._common import write_results


def timed(fn):
    wall, cpu = time.perf_counter(), time.process_time()
    out = fn()
    return out, time.perf_counter() - wall, time.process_time() - cpu


def networkx_route(graph, nulls: int, swaps: int, seed: int) -> None:
    import networkx as nx

    from topokit.convert import to_networkx

    base = to_networkx(graph.without_self_loops())
    for k in range(nulls):
        g = base.copy()
        nx.directed_edge_swap(g, nswap=swaps, max_tries=100 * swaps, seed=seed + k)
        nx.triadic_census(g)


def igraph_route(graph, nulls: int) -> None:
    from topokit.convert import to_igraph

    base = to_igraph(graph.without_self_loops())
    for _ in range(nulls):
        g = base.copy()
        g.rewire(10 * g.ecount(), "simple")  # trials, no loops; keeps in- and out-degrees
        g.triad_census()


def case(name, graph, nulls: int, baseline_nulls: int, seed: int = 0) -> dict:
    from topokit.motifs import census as census_mod
    from topokit.motifs import motif_profile

    adj = census_mod.binary_adjacency(graph)
    m = int(adj.sum())
    row = {"graph": name, "nodes": graph.n_nodes, "edges_without_self_loops": m, "nulls": nulls}
    for model in ("erdos_renyi", "degree", "degree_reciprocal"):
        prof, wall, cpu = timed(lambda model=model: motif_profile(graph, nulls, model, seed=seed))
        row[f"ours_{model}_s"] = wall
        row[f"ours_{model}_cpu_s"] = cpu
        if model != "erdos_renyi":
            row[f"ours_{model}_accepted_swaps_per_edge"] = prof.accepted_swaps_per_edge
    _, wall, _ = timed(lambda: census_mod.dense_census(np.repeat(adj[None], 100, axis=0), False))
    row["ours_census_per_graph_ms"] = wall / 100 * 1e3
    census_mod.igraph_census(adj)  # warm up (imports igraph)
    _, wall, _ = timed(lambda: [census_mod.igraph_census(adj) for _ in range(3)])
    row["igraph_census_per_graph_ms"] = wall / 3 * 1e3
    swaps = int(round(row["ours_degree_accepted_swaps_per_edge"] * m))
    _, wall, cpu = timed(lambda: networkx_route(graph, baseline_nulls, swaps, seed))
    row["networkx_route_s_per_1000"] = wall / baseline_nulls * 1000
    row["networkx_route_nulls_timed"] = baseline_nulls
    row["networkx_swaps_per_null"] = swaps
    _, wall, _ = timed(lambda: igraph_route(graph, max(2, baseline_nulls)))
    row["igraph_route_s_per_1000"] = wall / max(2, baseline_nulls) * 1000
    scale = 1000 / nulls
    row["speedup_vs_networkx"] = row["networkx_route_s_per_1000"] / (row["ours_degree_s"] * scale)
    row["speedup_vs_igraph"] = row["igraph_route_s_per_1000"] / (row["ours_degree_s"] * scale)
    return row


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--quick", action="store_true", help="fewer baseline nulls")
    args = parser.parse_args(argv)
    import atlas
    from atlas import presets

    net46 = presets.net46().to_graph()
    whole = atlas.load_connectome("ipsi", "nonzero").graph
    rows = [case("NET-46 (connectome)", net46, 1000, 5 if args.quick else 20),
            case("ipsi connectome", whole, 1000, 1 if args.quick else 2)]
    targets = {  # CPU seconds: the machine is shared, wall time also counts waiting for a core
        "NET-46 1000 degree nulls with census <= 1.5 s (cpu)": rows[0]["ours_degree_cpu_s"] <= 1.5,
        "NET-46 1000 degree nulls with census <= 1.5 s (wall)": rows[0]["ours_degree_s"] <= 1.5,
        "ipsi connectome 1000 degree nulls with census <= 60 s (cpu)": rows[1]["ours_degree_cpu_s"] <= 60,
        "ipsi connectome 1000 degree nulls with census <= 60 s (wall)": rows[1]["ours_degree_s"] <= 60,
    }
    write_results("motifs", {"cases": rows, "targets_met": targets, "load_average": os.getloadavg(),
                             "threads": os.environ.get("OPENBLAS_NUM_THREADS"),
                             "notes": "wall and CPU seconds on one core; baselines scaled from the nulls timed; "
                                      "self-loops ignored; swaps = proposals (10 per edge), as igraph's rewire"})
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
