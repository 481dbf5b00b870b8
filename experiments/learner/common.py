"""Shared helpers of the learner study: build policies, run one job, append a JSON line."""
from __future__ import annotations
import json, time, sys
from pathlib import Path
import numpy as np
import topokit
from atlas.presets import net46
from snn.policies import SNNPolicy, make_baseline
from snn.tasks import ARSConfig, Protocol, get_task
from snn.training import train

HERE = Path(__file__).parent
_graphs = {}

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

def run(tag, arch, task, seed, steps, ars, eval_episodes=3, eval_every=10_000, out="results.jsonl", **kw):
    pol = make_policy(arch, task, **kw)
    t = time.time()
    r = train(pol, task, seed=seed, ars=ars, protocol=Protocol(steps=steps, eval_every=eval_every,
                                                                eval_episodes=eval_episodes), progress=False)
    rec = {"tag": tag, "arch": arch, "task": task, "seed": seed, "steps": steps, "ars": ars.__dict__, "kw": kw,
           "final": r.final_mean, "auc": r.auc, "iters": r.iterations, "wall": time.time() - t,
           "curve": np.round(r.eval_mean, 1).tolist()}
    with open(HERE / out, "a") as f:
        f.write(json.dumps(rec) + "\n")
    return rec
