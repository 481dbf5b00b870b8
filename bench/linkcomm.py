"""Benchmarks of topokit.linkcomm against its code before issue 34 and a heap-based implementation of
Ahn et al.'s algorithm.

Each measured call follows one call on a 6-link graph in the same process (``warmup_call_s``: the
first call of a process loads numba's cached machine code, ~0.5 s once). Issue 34 targets: the connectome, every mode, single linkage <= 0.35 s, average <= 0.8 s, peak
<= 500 MB, the same bits for 1 and 2 numba threads; the 1M-edge random graph single linkage <= 15 s
and <= 3 GB, average linkage reported; peak memory at 10k, 100k and 1M links. ``before`` is the code
of ``--baseline-ref`` (``git archive`` of its ``topokit`` into a temporary folder), run the same way
in the same run. Connectome timings are the median of ``--repeats`` fresh processes (``seconds_all``:
every one), since a 2-core machine shared with other work gives single runs a spread of 2x.

Targets (issue 3): the full ipsilateral connectome, complete dendrogram + partition density at every
height, <= 2 s single / <= 10 s average linkage, <= 1 GB, in every mode; a random graph of 100,000
nodes and 1,000,000 edges, single linkage + D in <= 60 s and <= 8 GB. Each run is a fresh process
(time and peak RSS of that process); the baseline (tests/support/ahn_reference.py, the tests' oracle) runs on the same links.
On the large graph the baseline runs on a 10,000-node, 100,000-edge graph of the same mean degree
(ours is timed there too, for the ratio). ``--part paper`` tabulates the clusters at height 0.8
under each setting against Wang et al. 2024's "71 clusters in < 10, 30-60 and > 100 nodes".

    python -m bench.linkcomm [--part connectome|random|paper|all] [--skip-baseline] [--repeats 3]
"""

from __future__ import annotations

import argparse
import hashlib
import itertools
import json
import os
import resource
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

from bench._common import RESULTS, write_results

MODES = ("directed", "linkcomm", "undirected")
LINKAGES = ("single", "average")
BASELINE_REF = "93e8135"  # main before issue 34
_BEFORE: dict = {}  # "dir": the extracted topokit of the baseline ref, for this run


def _random_graph(n_nodes: int, n_edges: int, seed: int = 0):
    """G(n, M): n_edges distinct unordered pairs, uniform weights in [0.1, 1] (upper triangle)."""
    import scipy.sparse as sp

    from topokit import Graph

    rng = np.random.default_rng(seed)
    keys = np.empty(0, np.int64)
    while len(keys) < n_edges:
        i, j = rng.integers(0, n_nodes, (2, 2 * n_edges))
        ok = i < j
        keys = np.unique(np.r_[keys, i[ok] * n_nodes + j[ok]])
    keys = rng.permutation(keys)[:n_edges]
    w = rng.uniform(0.1, 1.0, n_edges)
    adj = sp.csr_array((w, (keys // n_nodes, keys % n_nodes)), shape=(n_nodes, n_nodes))
    return Graph(adj, name=f"gnm-{n_nodes}-{n_edges}")


def _graph(spec: dict):
    if spec["graph"] == "connectome":
        import atlas

        return atlas.load_connectome().graph
    return _random_graph(spec["nodes"], spec["edges"])


def measure(spec: dict) -> dict:
    """One run in this process: build the graph, time the clustering, report peak RSS."""
    from topokit.linkcomm import link_communities, select_links

    graph = _graph(spec)
    warmup = None
    if spec["impl"] in ("topokit", "before"):  # a process's first call loads numba's compiled code (ours)
        from topokit.examples import bowtie

        t0 = time.perf_counter()
        link_communities(bowtie(), mode=spec["mode"], linkage=spec["linkage"])
        warmup = time.perf_counter() - t0
    rss_before = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024
    t0 = time.perf_counter()
    if spec["impl"] in ("topokit", "before"):
        lc = link_communities(graph, mode=spec["mode"], linkage=spec["linkage"])
        digest = hashlib.sha256(lc.dendrogram.tobytes() + lc.partition_density.tobytes()).hexdigest()[:16]
        extra = {"n_links": lc.n_links, "best_height": lc.best_height, "best_density": lc.best_density,
                 "levels": len(lc.levels[0]), "sha256_z_and_d": digest}
    else:
        from tests.support.ahn_reference import link_clustering

        links = select_links(graph, spec["mode"])
        curve = link_clustering(links.sources, links.targets, links.weights, spec["mode"], spec["linkage"])
        extra = {"n_links": links.m, "levels": len(curve)}
    seconds = time.perf_counter() - t0
    peak = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024
    return {"seconds": seconds, "peak_rss_mb": peak, "rss_before_mb": rss_before, "warmup_call_s": warmup, **extra}


def _before_dir(ref: str = BASELINE_REF) -> str:
    if "dir" not in _BEFORE:
        tmp = tempfile.mkdtemp(prefix="topokit-before-")
        root = Path(__file__).resolve().parent.parent
        archive = subprocess.run(["git", "archive", ref, "topokit"], cwd=root, capture_output=True, check=True).stdout
        subprocess.run(["tar", "-x", "-C", tmp], input=archive, check=True)
        _BEFORE["dir"] = tmp
    return _BEFORE["dir"]


def _run(spec: dict, timeout: float, repeats: int = 1) -> dict:
    """``spec`` measured in ``repeats`` fresh processes: the run of median time, with every time."""
    runs = [_run_once(spec, timeout) for _ in range(repeats)]
    failed = [r for r in runs if "seconds" not in r]
    if failed or repeats == 1:
        return (failed or runs)[0]
    median = sorted(runs, key=lambda r: r["seconds"])[repeats // 2]
    return {**median, "seconds_all": [r["seconds"] for r in runs]}


def _run_once(spec: dict, timeout: float) -> dict:
    cmd = [sys.executable, "-m", "bench.linkcomm", "--measure", json.dumps(spec)]
    if spec["impl"] == "before":  # the baseline ref's topokit first on the path
        cmd = [sys.executable, "-c", f"import sys; sys.path.insert(0, {_before_dir()!r}); import topokit; "
               f"assert topokit.__file__.startswith({_before_dir()!r}); from bench.linkcomm import main; "
               f"sys.exit(main(['--measure', {json.dumps(spec)!r}]))"]
    env = {**os.environ, "NUMBA_NUM_THREADS": str(spec.get("threads", 2))}
    try:
        done = subprocess.run(cmd, capture_output=True, text=True, timeout=timeout, check=False, env=env)
    except subprocess.TimeoutExpired:
        return {"timeout_s": timeout}
    if done.returncode != 0:
        return {"error": done.stderr.strip().splitlines()[-1] if done.stderr.strip() else f"exit {done.returncode}"}
    return json.loads(done.stdout.strip().splitlines()[-1])


def _side_by_side(spec: dict, baseline: bool, timeout: float, before: bool = True, repeats: int = 1) -> dict:
    ours = _run({**spec, "impl": "topokit"}, timeout, repeats)
    row = {**spec, "topokit": ours}
    if before:
        old = _run({**spec, "impl": "before"}, timeout, repeats)
        row["before"] = old
        if "seconds" in old and "seconds" in ours:
            row["speedup_vs_before"] = old["seconds"] / ours["seconds"]
    if baseline:
        ref = _run({**spec, "impl": "ahn_heap"}, timeout)
        row["ahn_heap"] = ref
        if "seconds" in ref and "seconds" in ours:
            row["speedup"] = ref["seconds"] / ours["seconds"]
        elif "timeout_s" in ref and "seconds" in ours:  # the baseline did not finish: a lower bound
            row["speedup_at_least"] = ref["timeout_s"] / ours["seconds"]
    print(json.dumps(row), flush=True)
    return row


def connectome(baseline: bool, timeout: float, repeats: int) -> dict:
    rows = []
    for m, lk in itertools.product(MODES, LINKAGES):
        row = _side_by_side({"graph": "connectome", "mode": m, "linkage": lk}, baseline, timeout, repeats=repeats)
        one = _run({"graph": "connectome", "mode": m, "linkage": lk, "impl": "topokit", "threads": 1}, timeout, repeats)
        row["topokit_1_thread"] = one
        row["same_bits_1_and_2_threads"] = one.get("sha256_z_and_d") == row["topokit"].get("sha256_z_and_d")
        rows.append(row)
    target = {"single": 0.35, "average": 0.8}
    for r in rows:
        t = r["topokit"]
        r["meets_target"] = bool(t.get("seconds", np.inf) <= target[r["linkage"]] and t.get("peak_rss_mb", np.inf) <= 500
                                 and r["same_bits_1_and_2_threads"])
    return {"targets": {"seconds": target, "peak_rss_mb": 500, "same_bits_1_and_2_threads": True}, "runs": rows}


def random_graph(baseline: bool, timeout: float, nodes: int, edges: int) -> dict:
    big = _side_by_side({"graph": "random", "nodes": nodes, "edges": edges, "mode": "undirected",
                         "linkage": "single"}, False, max(timeout, 600))
    t = big["topokit"]
    big["meets_target"] = bool(t.get("seconds", np.inf) <= 15 and t.get("peak_rss_mb", np.inf) <= 3072)
    average = _side_by_side({"graph": "random", "nodes": nodes, "edges": edges, "mode": "undirected",
                             "linkage": "average"}, False, max(timeout, 600), before=False)
    # peak memory against the number of links (mean degree 20 throughout), both linkages
    growth = [{"links": e, **{lk: _run({"graph": "random", "nodes": e // 10, "edges": e, "mode": "undirected",
                                        "linkage": lk, "impl": "topokit"}, max(timeout, 600))
                              for lk in LINKAGES}}
              for e in (10_000, 100_000) if e < edges]
    growth.append({"links": edges, "single": big["topokit"], "average": average["topokit"]})
    out = {"targets": {"seconds": 15, "peak_rss_mb": 3072}, "full": big, "average_full": average, "memory_growth": growth}
    if baseline:
        out["subsample_for_ratio"] = _side_by_side({"graph": "random", "nodes": nodes // 10, "edges": edges // 10,
                                                    "mode": "undirected", "linkage": "single"}, True, timeout)
    return out


SETTINGS = [dict(mode=m, linkage=lk, diagonal=d, similarity=s, self_loops=sl)
            for m, lk, d, s, sl in itertools.product(MODES, LINKAGES, ("one", "mean"), ("tanimoto", "jaccard"), (False, True))
            if not (m == "linkcomm" and sl) and not (s == "jaccard" and d == "mean")]


def paper(height: float = 0.8) -> dict:
    """Clusters at the paper's cut height under each setting and edge rule (counting, as linkcomm's
    cutDendrogramAt does, clusters of >= 2 links), binned by node count."""
    from topokit.linkcomm import link_communities

    import atlas

    rows = []
    for rule in ("nonzero", "pvalue"):
        g = atlas.load_connectome(edge_rule=rule).graph
        for s in SETTINGS:
            part = link_communities(g, **s).cut(height)
            nodes = part.node_counts[part.nontrivial(2)]
            rows.append({"edge_rule": rule, **s, "clusters_all": part.n_clusters, "clusters": len(nodes),
                         "lt10_nodes": int((nodes < 10).sum()), "10_29": int(((nodes >= 10) & (nodes < 30)).sum()),
                         "30_60": int(((nodes >= 30) & (nodes <= 60)).sum()), "61_100": int(((nodes > 60) & (nodes <= 100)).sum()),
                         "gt100": int((nodes > 100).sum())})
            print(json.dumps(rows[-1]), flush=True)
    return {"height": height, "paper": {"clusters": 71, "node_sizes": "concentrated in < 10, 30-60 and > 100"}, "rows": rows}


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(prog="python -m bench.linkcomm", description=__doc__.split("\n\n")[0])
    ap.add_argument("--part", choices=("connectome", "random", "paper", "all"), default="all")
    ap.add_argument("--skip-baseline", action="store_true")
    ap.add_argument("--baseline-timeout", type=float, default=300.0, help="seconds per baseline run (default 300)")
    ap.add_argument("--nodes", type=int, default=100_000)
    ap.add_argument("--edges", type=int, default=1_000_000)
    ap.add_argument("--repeats", type=int, default=3, help="fresh processes per connectome timing, median kept (default 3)")
    ap.add_argument("--measure", help=argparse.SUPPRESS)
    args = ap.parse_args(argv)
    if args.measure:
        print(json.dumps(measure(json.loads(args.measure))))
        return 0
    path = RESULTS / "linkcomm.json"
    results = json.loads(path.read_text()) if path.exists() else {}
    results.pop("machine", None)
    parts = ("connectome", "random", "paper") if args.part == "all" else (args.part,)
    for part in parts:
        if part == "connectome":
            results["connectome"] = connectome(not args.skip_baseline, args.baseline_timeout, args.repeats)
        elif part == "random":
            results["random"] = random_graph(not args.skip_baseline, args.baseline_timeout, args.nodes, args.edges)
        else:
            results["paper"] = paper()
        write_results("linkcomm", results)
    return 0


if __name__ == "__main__":
    sys.exit(main())
