"""Motif profiles against null graphs: ours (numba threads: 2 and 1) vs the code before issue 34, the
networkx and igraph routes.

Targets (issue 34, the mixing criterion of issue 15): NET-46 1000 degree-preserving nulls with
censuses <= 0.3 s; the whole ipsilateral connectome (16,864 edges without self-loops) 1000 degree
nulls <= 5 s; ``degree_reciprocal`` within 1.5x of ``degree``; 2 threads >= 1.7x one thread, the
same bits. Baselines in the same run: the code of ``--baseline-ref`` (the commit before issue 34)
and of ``--previous-ref`` (the first compiled nulls, before the bit-row chains), each ``topokit``
extracted with ``git archive`` into a temporary folder and timed in a subprocess,
networkx ``directed_edge_swap`` + ``triadic_census`` per null (as many accepted swaps as ours
accepted), and igraph ``rewire`` (10 x edges trials) + igraph's C ``triad_census``; slow baselines run
a few nulls and are scaled to 1000. Where the time goes: the switch chains and the census of the
same nulls timed apart, on one thread (CPU seconds, best of 3). What two threads can gain on this
machine at the moment of the run: a control, a trivially parallel compiled loop (no memory traffic,
nothing shared) on 1 and 2 threads, timed just before each graph's rows; its speedup bounds ours, and
the share of a core one thread got (CPU / wall) says how busy the machine was.

    python -m bench.motifs                  # writes bench/results/motifs.json
    python -m bench.motifs --quick          # fewer baseline nulls
    python -m bench.motifs --no-baseline    # skip the older code
    python -m bench.motifs --graph ipsi --repeats 3   # one graph's row, best of 3 wall times
"""

from __future__ import annotations

import os

for _var in ("OPENBLAS_NUM_THREADS", "OMP_NUM_THREADS", "MKL_NUM_THREADS"):
    os.environ.setdefault(_var, "1")  # one core; effective when this module is imported before numpy

import argparse
import json
import subprocess
import sys
import tempfile
import time
from pathlib import Path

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


BASELINE_REF = "93e8135"  # main before issue 34
PREVIOUS_REF = "76b2fe2"  # issue 34's bit-row chains, before the census in the chain kernels and the work queue
GRAPHS = {"NET-46 (connectome)": "net46", "ipsi connectome": "ipsi"}
MODELS = ("erdos_renyi", "degree", "degree_reciprocal")


def load(key: str):
    import atlas
    from atlas import presets

    return presets.net46().to_graph() if key == "net46" else atlas.load_connectome("ipsi", "nonzero").graph


def baseline_times(ref: str, nulls: dict, keys=("net46", "ipsi"), repeats: int = 1) -> dict:
    """``motif_profile`` wall (and CPU) seconds per 1000 nulls (best of ``repeats``), per graph and model, under the
    code of ``ref`` (in a subprocess; ``nulls[key]`` nulls timed and scaled: the cost grows linearly with them)."""
    root = Path(__file__).resolve().parent.parent
    with tempfile.TemporaryDirectory() as tmp:
        archive = subprocess.run(["git", "archive", ref, "topokit"], cwd=root, capture_output=True, check=True).stdout
        subprocess.run(["tar", "-x", "-C", tmp], input=archive, check=True)
        script = (f"import json, sys, time; sys.path[:0] = [{tmp!r}, {str(root)!r}]\n"
                  "import topokit; assert topokit.__file__.startswith(" + repr(tmp) + ")\n"
                  "from bench.motifs import load, MODELS, GRAPHS\nout = {}\n"
                  f"for name, key in GRAPHS.items():\n    if key not in {tuple(keys)!r}: continue\n    g = load(key)\n"
                  "    for model in MODELS:\n"
                  f"        k = {nulls!r}[key]\n"
                  "        topokit.motif_profile(g, 2, model, seed=0)  # compile (numba code)\n"
                  f"        best = cpu = float('inf')\n        for _ in range({repeats}):\n"
                  "            t, c = time.perf_counter(), time.process_time(); p = topokit.motif_profile(g, k, model, seed=0)\n"
                  "            best, cpu = min(best, time.perf_counter() - t), min(cpu, time.process_time() - c)\n"
                  "        out[f'{name}|{model}'] = [best * 1000 / k, p.accepted_swaps_per_edge, k, cpu * 1000 / k]\n"
                  "print(json.dumps(out))\n")
        done = subprocess.run([sys.executable, "-c", script], cwd=root, capture_output=True, text=True, check=True)
    return json.loads(done.stdout.strip().splitlines()[-1])


def parallel_control(repeats: int = 3) -> dict:
    """A trivially parallel compiled loop (8 independent dependency chains of float work) on 1 and 2
    numba threads, best of ``repeats``: the speedup two threads can give here now, and the share of a
    core one thread got (CPU seconds / wall seconds)."""
    import numba

    @numba.njit(parallel=True)
    def spin(reps):
        out = np.zeros(8)
        for q in numba.prange(8):
            x = 0.0
            for i in range(reps):
                x = x * 0.999999 + i
            out[q] = x
        return out

    spin(10)
    best = {}
    for threads in (1, 2):
        numba.set_num_threads(threads)
        best[threads] = min((timed(lambda: spin(10_000_000))[1:] for _ in range(repeats)), key=lambda t: t[0])
    numba.set_num_threads(2)
    return {"control_2_threads_speedup": best[1][0] / best[2][0], "control_1thread_core_share": best[1][1] / best[1][0]}


def time_split(adj, nulls: int, reciprocal: bool) -> dict:
    """CPU seconds per 1000 nulls on one thread (best of 3): the switch chains, then the census of their graphs."""
    import numba

    from topokit.motifs import census as census_mod
    from topokit.nulls import _switched

    numba.set_num_threads(1)
    chains, census = [], []
    for _ in range(3):
        batch, _, cpu = timed(lambda: _switched(adj, nulls, reciprocal, 10, 5, np.random.default_rng(0)))
        chains.append(cpu)
        census.append(timed(lambda batch=batch: census_mod.bit_census(batch.adjacency))[2])
    numba.set_num_threads(2)
    return {"nulls_timed": nulls, "chains_cpu_s_per_1000": min(chains) / nulls * 1000,
            "census_cpu_s_per_1000": min(census) / nulls * 1000}


def case(name, graph, nulls: int, baseline_nulls: int, seed: int = 0, before: dict | None = None,
         previous: dict | None = None, repeats: int = 1) -> dict:
    import numba

    from topokit.motifs import census as census_mod
    from topokit.motifs import motif_profile

    adj = census_mod.binary_adjacency(graph)
    m = int(adj.sum())
    row = {"graph": name, "nodes": graph.n_nodes, "edges_without_self_loops": m, "nulls": nulls, **parallel_control()}
    for model in MODELS:
        profiles = {}
        for threads in (2, 1):
            numba.set_num_threads(threads)
            runs = [timed(lambda model=model: motif_profile(graph, nulls, model, seed=seed)) for _ in range(repeats)]
            prof, wall, cpu = min(runs, key=lambda run: run[1])  # best of the repeats (wall)
            profiles[threads] = prof
            tag = "" if threads == 2 else "_1thread"
            row[f"ours_{model}{tag}_s"] = wall
            row[f"ours_{model}{tag}_cpu_s"] = cpu
        numba.set_num_threads(2)
        row[f"ours_{model}_2_threads_speedup"] = row[f"ours_{model}_1thread_s"] / row[f"ours_{model}_s"]
        row[f"ours_{model}_1_and_2_threads_identical"] = bool(np.array_equal(profiles[1].null_counts, profiles[2].null_counts))
        if model != "erdos_renyi":
            row[f"ours_{model}_accepted_swaps_per_edge"] = profiles[2].accepted_swaps_per_edge
            row[f"ours_{model}_proposed_swaps_per_edge"] = profiles[2].mixing.proposed_per_edge
        if before:
            old_s, old_acc, old_nulls, _ = before[f"{name}|{model}"]
            row[f"before_{model}_s"] = old_s
            row[f"before_{model}_nulls_timed"] = old_nulls
            row[f"before_{model}_accepted_swaps_per_edge"] = old_acc
            row[f"speedup_{model}_vs_before"] = old_s / row[f"ours_{model}_s"]
        if previous:
            row[f"previous_{model}_s"], row[f"previous_{model}_cpu_s"] = previous[f"{name}|{model}"][0::3]
            row[f"speedup_{model}_vs_previous"] = row[f"previous_{model}_s"] / row[f"ours_{model}_s"]
            row[f"cpu_speedup_{model}_vs_previous"] = row[f"previous_{model}_cpu_s"] / row[f"ours_{model}_cpu_s"]
    row["ours_reciprocal_over_degree"] = row["ours_degree_reciprocal_s"] / row["ours_degree_s"]
    row["ours_reciprocal_over_degree_proposals"] = (row["ours_degree_reciprocal_proposed_swaps_per_edge"]
                                                    / row["ours_degree_proposed_swaps_per_edge"])
    row["ours_reciprocal_over_degree_1thread_cpu"] = (row["ours_degree_reciprocal_1thread_cpu_s"]
                                                       / row["ours_degree_1thread_cpu_s"])
    _, wall, _ = timed(lambda: census_mod.dense_census(np.repeat(adj[None], 100, axis=0), False))
    row["dense_matrix_census_per_graph_ms"] = wall / 100 * 1e3
    _, wall, _ = timed(lambda: census_mod.bit_census(np.repeat(adj[None], 100, axis=0)))
    row["ours_census_per_graph_ms"] = wall / 100 * 1e3
    for model in ("degree", "degree_reciprocal"):
        row[f"time_split_{model}_1thread"] = time_split(adj, 1000 if m < 2000 else 22, model == "degree_reciprocal")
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
    row["load_average_after"] = os.getloadavg()
    return row


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--quick", action="store_true", help="fewer baseline nulls")
    parser.add_argument("--no-baseline", action="store_true", help="skip the code before issue 34")
    parser.add_argument("--baseline-ref", default=BASELINE_REF, help="git commit of the 'before' code")
    parser.add_argument("--previous-ref", default=PREVIOUS_REF, help="git commit of the 'previous' code")
    parser.add_argument("--repeats", type=int, default=1, help="best of this many wall times (ours, previous)")
    parser.add_argument("--graph", choices=("net46", "ipsi", "all"), default="all",
                        help="rerun one graph's row, keeping the other from bench/results/motifs.json")
    args = parser.parse_args(argv)
    import topokit

    from bench._common import RESULTS

    keys = ("net46", "ipsi") if args.graph == "all" else (args.graph,)
    load_before = os.getloadavg()
    # the old connectome nulls ran in batches of 22: 110 of them (5 batches), scaled to 1000
    before = None if args.no_baseline else baseline_times(args.baseline_ref, {"net46": 1000, "ipsi": 110}, keys)
    previous = None if args.no_baseline else baseline_times(args.previous_ref, {"net46": 1000, "ipsi": 1000}, keys,
                                                            args.repeats)
    t0 = time.perf_counter()
    topokit.motif_profile(load("net46"), 10, "degree_reciprocal")  # compile (numba caches it on disk)
    first_call = time.perf_counter() - t0
    old_rows = {} if args.graph == "all" else {r["graph"]: r for r in json.loads((RESULTS / "motifs.json").read_text())["cases"]}
    rows = [case(name, load(key), 1000, (5 if args.quick else 20) if key == "net46" else (1 if args.quick else 2),
                 before=before, previous=previous, repeats=args.repeats) if key in keys else {**old_rows[name], "from_an_earlier_run": True}
            for name, key in GRAPHS.items()]
    targets = {
        "NET-46 1000 degree nulls with census <= 0.3 s (wall)": rows[0]["ours_degree_s"] <= 0.3,
        "ipsi connectome 1000 degree nulls with census <= 5 s (wall)": rows[1]["ours_degree_s"] <= 5,
        **{f"{r['graph']} degree_reciprocal <= 1.5x degree": r["ours_reciprocal_over_degree"] <= 1.5 for r in rows},
        **{f"{r['graph']} {model} 2 threads >= 1.7x 1 thread": r[f"ours_{model}_2_threads_speedup"] >= 1.7
           for r in rows for model in ("degree", "degree_reciprocal")},
        **{f"{r['graph']} {model} 1 and 2 threads bit-identical": r[f"ours_{model}_1_and_2_threads_identical"]
           for r in rows for model in MODELS},
    }
    write_results("motifs", {"cases": rows, "targets_met": targets, "baseline_ref": None if before is None else args.baseline_ref,
                             "previous_ref": None if previous is None else args.previous_ref, "repeats": args.repeats,
                             "first_call_s_with_compile": first_call,
                             "load_average_before": load_before, "load_average": os.getloadavg(),
                             "notes": "wall and CPU seconds; ours on 2 numba threads unless '_1thread'; 'before_*' = "
                                      "the baseline ref's code in the same run (a subprocess, BLAS on one thread; ipsi: 110 nulls "
                                      "scaled to 1000), 'previous_*' = the previous ref's, 1000 nulls, best of the repeats; "
                                      "baselines scaled from the nulls timed; self-loops ignored; control_* = a trivially "
                                      "parallel loop timed before each graph's rows: its 2-thread speedup bounds ours"})
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
