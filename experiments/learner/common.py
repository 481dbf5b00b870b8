"""Shared helpers of the learner study: build policies, run one job, append a JSON line.

Results live in ``experiments/learner/results/`` (committed), or in the folder named by the
environment variable ``LEARNER_RESULTS`` (a fresh rerun elsewhere: ``rounds.py --results DIR``).
A (tag, task, steps, seed) already in the output file is not run again, so a rerun resumes."""
from __future__ import annotations

import json
import os
import time
from pathlib import Path

import numpy as np

import topokit

from atlas.presets import net46
from snn.policies import SNNPolicy, make_baseline
from snn.tasks import Protocol, get_task
from snn.training import train

HERE = Path(__file__).resolve().parent
RESULTS = Path(os.environ.get("LEARNER_RESULTS") or HERE / "results")
CACHE = HERE / "cache"   # snn.scoring's job cache (not committed)
_graphs = {}


def results_path(name) -> Path:
    """A result file by name, inside RESULTS (an absolute ``name`` is taken as it is)."""
    return RESULTS / name


def tune_storage() -> str:
    """The optuna storage of every tuning study: ``sqlite:///`` + RESULTS/tune.db (resumable)."""
    RESULTS.mkdir(parents=True, exist_ok=True)
    return f"sqlite:///{results_path('tune.db')}"


def graph(name):
    if name not in _graphs:
        g = net46()
        _graphs["NET-46"] = g
        _graphs["NET-Rand"] = topokit.net_rand(g, seed=0)
    return _graphs[name]

def spaces(task):
    return get_task(task).spaces()

def make_policy(arch, task, **kw):
    obs, act = spaces(task)
    if arch in ("NET-46", "NET-Rand"):
        return SNNPolicy.from_graph(graph(arch), obs, act, **kw)
    n = SNNPolicy.from_graph(graph("NET-46"), obs, act).n_params
    return make_baseline(arch, obs, act, n_params=n)


def finished(out) -> dict:
    """{(tag, task, steps, seed): record} of the records already in the results file ``out``."""
    path = results_path(out)
    if not path.exists():
        return {}
    recs = (json.loads(line) for line in path.read_text().splitlines() if line.strip())
    return {(r["tag"], r["task"], r["steps"], r["seed"]): r for r in recs}


def run(tag, arch, task, seed, steps, ars, eval_episodes=3, eval_every=10_000, out="results.jsonl", **kw):
    done = finished(out).get((tag, task, steps, seed))
    if done is not None:
        return done
    pol = make_policy(arch, task, **kw)
    t = time.time()
    r = train(pol, task, seed=seed, ars=ars, protocol=Protocol(steps=steps, eval_every=eval_every,
                                                                eval_episodes=eval_episodes), progress=False)
    rec = {"tag": tag, "arch": arch, "task": task, "seed": seed, "steps": steps, "ars": ars.__dict__, "kw": kw,
           "final": r.final_mean, "auc": r.auc, "iters": r.iterations, "wall": time.time() - t,
           "curve": np.round(r.eval_mean, 1).tolist()}
    path = results_path(out)
    path.parent.mkdir(parents=True, exist_ok=True)
    with open(path, "a") as f:
        f.write(json.dumps(rec) + "\n")
    return rec
