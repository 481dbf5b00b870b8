"""Benchmarks of the topology search (results: bench/results/search.json).

- decision cost: simulated races (:func:`snn.racing.race` on jobs drawn from known reward
  distributions), ``--races`` races of K = 20 candidates per scenario. Per seed, reward = mean +
  sd * (rho z_seed + sqrt(1 - rho^2) e), sd = 30% of the mean reward (the study's HalfCheetah spread),
  rho = 0.3 (a shared seed effect). Scenarios for the candidates' true means: N(1500, 250),
  N(1500, 500) and 2000 - Exp(400) (many near the top, a tail of poor ones). Compared with the uniform design (10
  seeds per candidate, pick the best mean): error rate (the pick is not the true best), mean regret,
  and the steps spent, with the race's budget 1/1, 1/2 and 1/3 of the uniform design's, all on the
  same simulated jobs (common random numbers: ``difference_standard_error`` is the Monte-Carlo error
  of race minus uniform). The race runs with its defaults (2 seeds in round 1, 2 ceil(log2 K)
  rounds) and confidence 0.95, not tuned. Honesty of "separated": the share of separated winners
  that are the true best, with extra races at 3x the budget where separations are common. Reference:
  ``oracle_thompson_error``, top-two Thompson sampling one job at a time that is told the true prior
  of the means and the noise level (what no real race knows), on the same jobs.
- job throughput: the same 16 MountainCar training jobs (a small SNN, 400k steps each, ~4 s) through
  :func:`snn.score` with the process backend (1 and 2 workers) and with Ray (2 CPUs), side by side in
  one run: jobs per second and the ratios (targets: Ray >= 0.9x process at the same worker count,
  2 processes >= 1.8x one). One worker runs the jobs in this process; two start a process pool per
  call, whose start-up (``pool_startup_s``: two one-step jobs) is part of every 2-worker time.

    python -m bench.search [--races N] [--part decision|throughput] [--quick]
"""

from __future__ import annotations

import argparse
import tempfile
import time

import numpy as np

from bench._common import write_results
from snn.racing import race

K = 20
SCENARIOS = {"normal(1500, 250)": lambda rng: rng.normal(1500, 250, K),
             "normal(1500, 500)": lambda rng: rng.normal(1500, 500, K),
             "2000 - exp(400)": lambda rng: 2000 - rng.exponential(400, K)}
PRIORS = {"normal(1500, 250)": (1500, 250), "normal(1500, 500)": (1500, 500), "2000 - exp(400)": (1600, 400)}


def simulated(means, rng, n_seeds: int, cv=0.3, rho=0.3):
    """The rewards of every (candidate, seed) job of one simulated race, drawn once up front from their
    known distributions (so the uniform design and the race at every budget see the same jobs), and
    ``evaluate({name: seeds})`` reading them."""
    sd = cv * float(np.mean(np.abs(means)))
    shared = rng.standard_normal(n_seeds)
    table = means[:, None] + sd * (rho * shared + np.sqrt(1 - rho**2) * rng.standard_normal((len(means), n_seeds)))

    def evaluate(plan):
        return {n: table[int(n), list(seeds)].tolist() for n, seeds in plan.items()}

    return table, evaluate


def oracle_thompson(table, budget: int, noise_sd: float, prior, rng) -> int:
    """A reference allocation that knows what the race must estimate: top-two Thompson sampling (Russo
    2016) one job at a time, with the scenario's true prior of the means (``prior``: mean, sd), the
    true seed noise and normal posteriors; one seed each first. Returns its pick (best posterior mean)."""
    m0, tau = prior
    n = np.ones(len(table), int)
    total = table[:, 0].astype(float)
    for _ in range(budget - len(table)):
        precision = 1 / tau**2 + n / noise_sd**2
        mean, sd = (m0 / tau**2 + total / noise_sd**2) / precision, 1 / np.sqrt(precision)
        first = pick = int(np.argmax(mean + sd * rng.standard_normal(len(n))))
        for _ in range(100 if rng.random() < 0.5 else 0):  # half the time: the challenger
            pick = int(np.argmax(mean + sd * rng.standard_normal(len(n))))
            if pick != first:
                break
        total[pick] += table[pick, n[pick]]
        n[pick] += 1
    precision = 1 / tau**2 + n / noise_sd**2
    return int(np.argmax((m0 / tau**2 + total / noise_sd**2) / precision))


def decision_cost(races: int, seed: int = 7) -> dict:
    """Error rate, regret and steps of the race against uniform 10 seeds on the same simulated jobs,
    and how often a winner the race calls separated is the true best (pooled over every scenario
    and budget, with its Clopper-Pearson 95% interval)."""
    import gc

    gc.freeze()  # statsmodels' Holm calls gc.collect(); freezing what is loaded makes that cheap
    out, names, uniform_jobs = {}, [str(i) for i in range(K)], 10 * K
    separated = correct = 0
    for s_index, (label, draw) in enumerate(SCENARIOS.items()):
        rows = {}
        for fraction in (1, 2, 3):
            wrong_u, wrong_r, wrong_o, n_sep, n_sep_right = [], [], [], 0, 0
            regret_u = regret_r = 0.0
            spent = []
            for k in range(races):
                rng = np.random.default_rng([seed, s_index, k])
                means = draw(rng)
                table, evaluate = simulated(means, rng, uniform_jobs)
                best = int(np.argmax(means))
                pick_u = int(np.argmax(table[:, :10].mean(axis=1)))
                result = race(evaluate, names, steps_per_job=1, budget=uniform_jobs // fraction, confidence=0.95)
                pick_r = int(result.winner)
                wrong_o.append(oracle_thompson(table, uniform_jobs // fraction, 0.3 * float(np.mean(np.abs(means))),
                                               PRIORS[label], rng) != best)
                wrong_u.append(pick_u != best)
                wrong_r.append(pick_r != best)
                regret_u += means[best] - means[pick_u]
                regret_r += means[best] - means[pick_r]
                n_sep += result.separated
                n_sep_right += result.separated and pick_r == best
                spent.append(result.env_steps_total)
            rows[f"budget 1/{fraction}"] = {
                "uniform_error": float(np.mean(wrong_u)), "race_error": float(np.mean(wrong_r)),
                # Monte-Carlo standard error of race_error - uniform_error (paired: the same races)
                "difference_standard_error": float(np.std(np.subtract(wrong_r, wrong_u, dtype=float), ddof=1)
                                                   / np.sqrt(races)),
                "oracle_thompson_error": float(np.mean(wrong_o)),
                "uniform_regret": regret_u / races, "race_regret": regret_r / races,
                "steps_ratio_uniform_over_race": uniform_jobs / float(np.mean(spent)),
                "separated": n_sep, "separated_and_true_best": n_sep_right}
            separated += n_sep
            correct += n_sep_right
            print(label, fraction, rows[f"budget 1/{fraction}"], flush=True)
        out[label] = rows
    out["separated_winner_is_true_best"] = separation_check(races // 2, separated, correct, seed)
    return out


def separation_check(races: int, separated: int, correct: int, seed: int) -> dict:
    """How often a winner the race calls separated at 95% is the true best: the separations of the
    races above plus ``races`` more per scenario at 3x the uniform budget (30 seeds per candidate),
    where separations are common; the rate with its Clopper-Pearson 95% interval."""
    from statsmodels.stats.proportion import proportion_confint

    names = [str(i) for i in range(K)]
    for s_index, draw in enumerate(SCENARIOS.values()):
        for k in range(races):
            rng = np.random.default_rng([seed, 100 + s_index, k])
            means = draw(rng)
            _, evaluate = simulated(means, rng, 30 * K)
            result = race(evaluate, names, steps_per_job=1, budget=30 * K, confidence=0.95)
            separated += result.separated
            correct += result.separated and int(result.winner) == int(np.argmax(means))
    low, high = proportion_confint(correct, separated, alpha=0.05, method="beta") if separated else (None, None)
    return {"separated": separated, "true_best": correct, "rate": correct / separated if separated else None,
            "ci95": [low, high], "claimed_confidence": 0.95, "extra_races_per_scenario_at_3x_budget": races}


def job_throughput(n_jobs: int = 16, steps: int = 400_000) -> dict:
    """Jobs per second of snn.score with 1 and 2 local processes and 2 Ray workers, side by side.
    A job is a tiny MountainCar run of ``steps`` (400k: ~3-4 s on one core here, so a pool's start-up
    is not the measurement; the study's real jobs take 10 s to minutes)."""
    from topokit import LayeredGraph

    from snn.scoring import score
    from snn.tasks import ARSConfig, Protocol

    graph = LayeredGraph(tuple("abcdef"), ("input", "input", "hidden", "hidden", "motor", "motor"),
                         [0, 1, 2, 3, 2], [2, 3, 4, 5, 5], [1.0, 0.5, 2.0, 0.3, 1.0], [1, -1, 1, 1, -1], name="g")
    kwargs = dict(task="MountainCarContinuous-v0", seeds=n_jobs, ars=ARSConfig(8, 4, 0.02, 0.3), progress=False,
                  protocol=Protocol(steps=steps, eval_every=steps, eval_episodes=2))

    def seconds(**options) -> float:
        with tempfile.TemporaryDirectory() as cache:
            start = time.perf_counter()
            score({"g": graph}, cache_dir=cache, **{**kwargs, **options})
            return time.perf_counter() - start

    def timed(**options) -> float:
        return n_jobs / seconds(**options)

    import os

    import ray

    from snn.evaluator import connect_ray

    load_before = os.getloadavg()[0]  # other users of the CPUs make every ratio here smaller
    timed(jobs=2)  # warm the compile cache and the forkserver
    pool_startup = seconds(jobs=2, seeds=2, protocol=Protocol(steps=1, eval_every=1, eval_episodes=1, max_episode_steps=1))
    connect_ray(2)
    timed(backend="ray")  # warm the Ray workers
    rounds = [{"process_1": timed(jobs=1), "process_2": timed(jobs=2), "ray_2": timed(backend="ray")} for _ in range(2)]
    ray.shutdown()
    best = {k: max(r[k] for r in rounds) for k in rounds[0]}
    return {"jobs_per_s": best, "ray_over_process_2": best["ray_2"] / best["process_2"],
            "process_2_over_1": best["process_2"] / best["process_1"], "n_jobs": n_jobs, "steps_per_job": steps,
            "pool_startup_s": pool_startup,
            "rounds": rounds, "load_average_1min": [load_before, os.getloadavg()[0]], "cpu_count": os.cpu_count()}


def main(argv=None) -> int:
    p = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("--races", type=int, default=200)
    p.add_argument("--part", choices=("decision", "throughput"), default=None, help="run one part only")
    p.add_argument("--quick", action="store_true", help="20 races, no throughput")
    p.add_argument("--steps-per-job", type=int, default=400_000, help="training steps of each throughput job (default 400k)")
    args = p.parse_args(argv)
    results = {}
    if args.part in (None, "decision"):
        results["decision_cost"] = decision_cost(20 if args.quick else args.races)
    if args.part in (None, "throughput") and not args.quick:
        results["job_throughput"] = job_throughput(steps=args.steps_per_job)
    write_results(f"search_{args.part}" if args.part else "search", results)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
