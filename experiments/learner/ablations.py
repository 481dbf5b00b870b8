"""Issue 12, item 4: can the topology matter at all? NET-46 against controls that destroy one part of
its structure, each trained by the same ARS (the task's SNN default, ``snn.tasks``) under the paper's
protocol (300k steps, 10 noise-free episodes every 10k), seeds 0-9.

Controls (topokit.controls, topokit.net_rand); control k of a family is drawn with seed k and trained
with seed k, so the ablation averages over the family, not over one lucky draw:
  shuffled   NET-46's edges and signs, its weights permuted over the edges      (shuffle_weights)
  degree     degree-preserving NET-Rand: every node's in/out-degree kept       (net_rand null_model="degree")
  uniform    the paper's NET-Rand: G(n, m) on NET-46's nodes, weights shuffled  (net_rand null_model="erdos_renyi")
  dense      a complete digraph of 30 nodes (8 input, 20 hidden, 2 motor): 870 synapses vs 872 (dense_like)

Usage: python experiments/learner/ablations.py [TASK ...]  (default HalfCheetah-v4 MountainCarContinuous-v0)
Jobs go through snn.score's cache (experiments/learner/cache, not committed: resumable after a kill);
each finished (task, variant, seed) is appended to results/ablations/<task>.jsonl (committed) and
skipped on rerun. tools/learner_report.py turns these into docs/learner/report.md.
"""
from __future__ import annotations

import json
import sys
from pathlib import Path

import numpy as np

import topokit

from atlas.presets import net46
from snn.scoring import score

sys.path.insert(0, str(Path(__file__).resolve().parent))
from common import CACHE, results_path  # noqa: E402

SEEDS = range(10)
VARIANTS = {
    "NET-46": lambda g, k: g,
    "shuffled": lambda g, k: topokit.shuffle_weights(g, seed=k, name=f"NET-46 weights shuffled #{k}"),
    "degree": lambda g, k: topokit.net_rand(g, null_model="degree", seed=k, name=f"NET-Rand degree #{k}"),
    "uniform": lambda g, k: topokit.net_rand(g, null_model="erdos_renyi", seed=k, name=f"NET-Rand uniform #{k}"),
    "dense": lambda g, k: topokit.dense_like(g, seed=k, name=f"dense-30 #{k}"),
}


def ablation_path(task: str) -> Path:
    return results_path("ablations") / f"{task}.jsonl"


def finished(task: str) -> set[tuple[str, int]]:
    path = ablation_path(task)
    if not path.exists():
        return set()
    return {(r["variant"], r["seed"]) for r in map(json.loads, path.read_text().splitlines())}


def main(tasks):
    reference = net46()
    for task in tasks:
        done = finished(task)
        path = ablation_path(task)
        path.parent.mkdir(parents=True, exist_ok=True)
        for seed in SEEDS:  # seed-major: after any interruption every variant has about as many seeds
            for variant, make in VARIANTS.items():
                if (variant, seed) in done:
                    continue
                graph = make(reference, seed)
                table = score({variant: graph}, task, seeds=[seed], cache_dir=CACHE, progress=False)
                result = table.results[0][0]
                record = {"task": task, "variant": variant, "seed": seed, "graph": graph.name,
                          "n_edges": graph.n_edges, "n_params": len(result.theta), "ars": result.config["ars"],
                          "final": result.final_mean, "auc": result.auc, "wall_s": round(result.wall_s, 1),
                          "eval_steps": result.eval_steps.tolist(), "curve": np.round(result.eval_mean, 2).tolist()}
                with open(path, "a") as f:
                    f.write(json.dumps(record) + "\n")
                print(task, variant, seed, round(result.final_mean, 1), round(result.wall_s, 1), flush=True)


if __name__ == "__main__":
    main(sys.argv[1:] or ["HalfCheetah-v4", "MountainCarContinuous-v0"])
