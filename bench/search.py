"""Benchmarks of the topology search (results: bench/results/search.json).

- decision cost: simulated races (:func:`snn.race.race` on jobs drawn from known reward
  distributions), ``--races`` races of K = 20 candidates per scenario. Per seed, reward = mean +
  sd * (rho z_seed + sqrt(1 - rho^2) e), sd = 30% of the mean reward (the study's HalfCheetah spread),
  rho = 0.3 (a shared seed effect). Scenarios for the candidates' true means: N(1500, 250),
  N(1500, 500) and 2000 - Exp(400) (a few good, many poor). Compared with the uniform design (10
  seeds per candidate, pick the best mean): error rate (the pick is not the true best), mean regret,
  and the steps spent, with the race's budget 1/1, 1/2 and 1/3 of the uniform design's. The race runs
  with ``min_seeds=2`` (the fewest a paired t-test takes) and confidence 0.95, not tuned.
- job throughput: the same 8 MountainCar training jobs (a small SNN, 100k steps each) through
  :func:`snn.score` with the process backend (1 and 2 workers) and with Ray (2 CPUs), side by side in
  one run: jobs per second and the ratios (targets: Ray >= 0.9x process at the same worker count,
  2 processes >= 1.8x one).

    python -m bench.search [--races N] [--part decision|throughput] [--quick]
"""

from __future__ import annotations

import argparse
import tempfile
import time

import numpy as np

from bench._common import write_results
from snn.race import race

K = 20
SCENARIOS = {"normal(1500, 250)": lambda rng: rng.normal(1500, 250, K),
             "normal(1500, 500)": lambda rng: rng.normal(1500, 500, K),
             "2000 - exp(400)": lambda rng: 2000 - rng.exponential(400, K)}


def simulated(means, rng, cv=0.3, rho=0.3):
    """evaluate(names, seeds) drawing each (candidate, seed) job once from its known distribution."""
    sd = cv * float(np.mean(np.abs(means)))
    drawn, shared = {}, {}

    def evaluate(names, seeds):
        for n in names:
            for s in seeds:
                if (n, s) not in drawn:
                    z = shared.setdefault(s, rng.standard_normal())
                    drawn[n, s] = means[int(n)] + sd * (rho * z + np.sqrt(1 - rho**2) * rng.standard_normal())
        return [[drawn[n, s] for s in seeds] for n in names]

    return evaluate


def decision_cost(races: int, seed: int = 7) -> dict:
    out = {}
    names = [str(i) for i in range(K)]
    uniform_jobs = 10 * K
    for label, draw in SCENARIOS.items():
        rows = {}
        for fraction in (1, 2, 3):
            rng = np.random.default_rng(seed)
            wrong_u = wrong_r = 0
            regret_u = regret_r = 0.0
            spent = []
            for _ in range(races):
                means = draw(rng)
                best = int(np.argmax(means))
                evaluate = simulated(means, rng)
                pick_u = int(np.argmax(np.mean(evaluate(names, list(range(10))), axis=1)))
                result = race(evaluate, names, steps_per_job=1, budget=uniform_jobs // fraction, confidence=0.95,
                              min_seeds=2, seeds=range(1000, 1000 + uniform_jobs))
                pick_r = int(result.winner)
                wrong_u += pick_u != best
                wrong_r += pick_r != best
                regret_u += means[best] - means[pick_u]
                regret_r += means[best] - means[pick_r]
                spent.append(result.env_steps_total)
            rows[f"budget 1/{fraction}"] = {
                "uniform_error": wrong_u / races, "race_error": wrong_r / races,
                "uniform_regret": regret_u / races, "race_regret": regret_r / races,
                "steps_ratio_uniform_over_race": uniform_jobs / float(np.mean(spent))}
            print(label, fraction, rows[f"budget 1/{fraction}"], flush=True)
        out[label] = rows
    return out


def job_throughput(n_jobs: int = 8, steps: int = 100_000) -> dict:
    from snn.score import score
    from snn.tasks import ARSConfig, Protocol
    from topokit import LayeredGraph

    graph = LayeredGraph(tuple("abcdef"), ("input", "input", "hidden", "hidden", "motor", "motor"),
                         [0, 1, 2, 3, 2], [2, 3, 4, 5, 5], [1.0, 0.5, 2.0, 0.3, 1.0], [1, -1, 1, 1, -1], name="g")
    kwargs = dict(task="MountainCarContinuous-v0", seeds=n_jobs, ars=ARSConfig(8, 4, 0.02, 0.3), progress=False,
                  protocol=Protocol(steps=steps, eval_every=steps, eval_episodes=2))

    def timed(**options) -> float:
        with tempfile.TemporaryDirectory() as cache:
            start = time.perf_counter()
            score({"g": graph}, cache_dir=cache, **kwargs, **options)
            return n_jobs / (time.perf_counter() - start)

    import ray

    from snn.parallel import connect_ray

    timed(jobs=2)  # warm the compile cache and the forkserver
    connect_ray(2)
    timed(backend="ray")  # warm the Ray workers
    rounds = [{"process_1": timed(jobs=1), "process_2": timed(jobs=2), "ray_2": timed(backend="ray")} for _ in range(2)]
    ray.shutdown()
    best = {k: max(r[k] for r in rounds) for k in rounds[0]}
    return {"jobs_per_s": best, "ray_over_process_2": best["ray_2"] / best["process_2"],
            "process_2_over_1": best["process_2"] / best["process_1"], "n_jobs": n_jobs, "steps_per_job": steps,
            "rounds": rounds}


def main(argv=None) -> int:
    p = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("--races", type=int, default=200)
    p.add_argument("--part", choices=("decision", "throughput"), default=None, help="run one part only")
    p.add_argument("--quick", action="store_true", help="20 races, no throughput")
    args = p.parse_args(argv)
    results = {}
    if args.part in (None, "decision"):
        results["decision_cost"] = decision_cost(20 if args.quick else args.races)
    if args.part in (None, "throughput") and not args.quick:
        results["job_throughput"] = job_throughput()
    write_results(f"search_{args.part}" if args.part else "search", results)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
