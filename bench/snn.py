"""Benchmarks of the snn package, side by side in one run (results: bench/results/snn.json).

- throughput: lockstep ARS rollouts of NET-46 on HalfCheetah-v5 (2N = 64 policies, 1000-step
  episodes) in env steps/s vs raw gymnasium ``env.step`` with random actions, same core (target >= 0.8x);
  also against bare ``mujoco.mj_step`` (the physics floor no training loop can beat);
- workers: the same batch with 2 worker processes vs 1 (target >= 1.7x; other users share the cores);
- training_run: 3 whole ARS iterations (N = 32) of NET-46 on HalfCheetah-v5, steps/s vs raw;
- network: NET-46 network step for B = 64 copies, us per copy per env step (6 unfolds; target <= 20);
- memory: peak resident memory of a NET-46 HalfCheetah training run (target <= 2 GB);
- learning: MountainCarContinuous-v0 NET-46 final evaluation over seeds (target >= 90 in 8 of 10
  seeds within 300k steps) and HalfCheetah-v5 NET-46 final reward vs the paper's 2468.18 +- 962.36.
- physics floor (``--physics-floor``, :mod:`bench.envbatch`): ARS rollouts on Humanoid-v4,
  HumanoidStandup-v4 and HalfCheetah-v5 vs a bare ``mj_step`` (+ ``mj_rnePostConstraint``) loop, side
  by side (results: bench/results/envbatch.json).

    python -m bench.snn [--quick] [--mc-seeds N] [--hc-seeds N] [--hc-steps N] [--jobs N] [--physics-floor]
"""

from __future__ import annotations

import argparse
import resource
import tempfile
import time
from dataclasses import asdict

import numpy as np

from bench._common import write_results
from brain_topokit.study.paper import paper_score

PAPER = paper_score("HalfCheetah", "NET-46")


def raw_env_steps_per_s(env_id: str, seconds: float, n_envs: int = 1) -> float:
    """Plain ``gym.make(env_id).step`` with pre-drawn random actions; ``n_envs`` > 1 steps that many
    environments round robin (what lockstep rollouts do, minus the policy: shows the cache cost)."""
    import gymnasium as gym

    envs = [gym.make(env_id) for _ in range(n_envs)]
    for i, env in enumerate(envs):
        env.reset(seed=i)
    actions = np.random.default_rng(0).uniform(-1, 1, (4096,) + envs[0].action_space.shape).astype(np.float32)
    steps, start = 0, time.perf_counter()
    while time.perf_counter() - start < seconds:
        env = envs[steps % n_envs]
        _, _, term, trunc, _ = env.step(actions[steps % 4096])
        steps += 1
        if term or trunc:
            env.reset()
    elapsed = time.perf_counter() - start
    for env in envs:
        env.close()
    return steps / elapsed


def raw_physics_steps_per_s(env_id: str, seconds: float) -> float:
    """The floor under any training loop: ``mujoco.mj_step(model, data, nstep=frame_skip)`` alone
    with pre-drawn random controls (no observation, reward or Python of gymnasium's ``env.step``)."""
    import gymnasium as gym
    import mujoco

    env = gym.make(env_id).unwrapped
    env.reset(seed=0)
    model, data, frame_skip = env.model, env.data, env.frame_skip
    actions = np.random.default_rng(0).uniform(-1, 1, (4096,) + env.action_space.shape)
    steps, start = 0, time.perf_counter()
    while time.perf_counter() - start < seconds:
        data.ctrl[:] = actions[steps % 4096]
        mujoco.mj_step(model, data, nstep=frame_skip)
        steps += 1
        if steps % 1000 == 0:
            env.reset()
    elapsed = time.perf_counter() - start
    env.close()
    return steps / elapsed


def env_batch_name(task) -> str:
    """Which :mod:`snn.envbatch` class the rollouts of ``task`` step their environments with."""
    from snn.envbatch import env_batch

    batch = env_batch(task.make)
    batch.close()
    return type(batch).__name__


def rollout_steps_per_s(policy, task, workers: int, batch: int, max_steps: int) -> float:
    from snn.evaluator import Evaluator

    rng = np.random.default_rng(0)
    params = policy.init_params(0) + 0.03 * rng.standard_normal((batch, policy.n_params))
    mean, std = np.zeros(policy.obs_dim), np.ones(policy.obs_dim)
    with Evaluator(policy, task, workers=workers) as ev:
        ev.run(params, np.arange(batch), mean, std, max_steps=5)  # warm up: create every environment
        start = time.perf_counter()
        out = ev.run(params, np.arange(batch), mean, std, max_steps=max_steps)
        return out.lengths.sum() / (time.perf_counter() - start)


def training_run_steps_per_s(policy, task, raw: float, quick: bool) -> dict:
    """A whole ARS run with the task's SNN default (``Task.ars_for("snn")``; HalfCheetah N = 2, so 4
    episodes per iteration), 3 iterations, one evaluation episode at the start and the end: training env steps per wall second,
    everything included (rollouts, updates, normaliser), next to the raw ``env.step`` rate."""
    from snn.tasks import Protocol
    from snn.training import train

    steps = 3 * 2 * task.ars_for("snn").n_directions * (1000 if not quick else 100)
    protocol = Protocol(steps=steps, eval_every=10 * steps, eval_episodes=1, max_episode_steps=1000 if not quick else 100)
    run = train(policy, task, seed=0, protocol=protocol, progress=False)
    return {"iterations": run.iterations, "train_steps": run.train_steps, "steps_per_s": run.steps_per_s,
            "ratio_to_raw_env_step": run.steps_per_s / raw}


def network_us_per_copy(policy, batch: int = 64, repeats: int = 300) -> dict:
    rng = np.random.default_rng(0)
    params = policy.init_params(0) + 0.03 * rng.standard_normal((batch, policy.n_params))
    ctrl = policy.controller(params)
    x = rng.standard_normal((batch, policy.obs_dim))
    for _ in range(10):
        ctrl.act(x)
    start = time.perf_counter()
    for _ in range(repeats):
        ctrl.act(x)
    act = (time.perf_counter() - start) / repeats
    net = policy.network
    v, cur = net.rest(batch), np.zeros((net.n_neurons, batch), np.float32)
    start = time.perf_counter()
    for _ in range(repeats):
        v = net.simulate(v, cur, ctrl.w).v
    sim = (time.perf_counter() - start) / repeats
    return {"batch": batch, "unfolds": net.unfolds, "policy_act_us_per_copy": act / batch * 1e6,
            "network_simulate_us_per_copy": sim / batch * 1e6, "target_us": 20.0}


def compare(graph, args) -> dict:
    """The paper's comparison: NET-46, NET-Rand (uniform, seed 0), MLP and LSTM of NET-46's parameter
    count, all trained under the same budget by ARS with each family's task default (``Task.ars_for``)."""
    from topokit.netrand import net_rand

    from snn.scoring import score
    from snn.tasks import Protocol

    entries = {"NET-46": graph, "NET-Rand": net_rand(graph, seed=0, name="NET-Rand"), "mlp": "mlp", "lstm": "lstm"}
    with tempfile.TemporaryDirectory() as cache:
        table = score(entries, task=args.compare_task, seeds=args.compare_seeds, jobs=args.jobs,
                      protocol=Protocol(steps=args.compare_steps), cache_dir=cache, progress=False)
    frame = table.to_frame()
    return {"task": args.compare_task, "steps": args.compare_steps, "seeds": args.compare_seeds,
            "ars": "each family's task default (snn.tasks)",
            "table": frame.to_dict(orient="records"),
            "final_per_seed": {name: [r.final_mean for r in runs] for name, runs in zip(table.names, table.results)}}


def main(argv=None) -> int:
    from atlas.presets import net46
    from snn.policies import SNNPolicy
    from snn.scoring import score
    from snn.tasks import Protocol, get_task
    from snn.training import train

    ap = argparse.ArgumentParser(prog="python -m bench.snn")
    ap.add_argument("--quick", action="store_true", help="tiny learning budgets (smoke run)")
    ap.add_argument("--mc-seeds", type=int, default=10)
    ap.add_argument("--hc-seeds", type=int, default=10)
    ap.add_argument("--hc-steps", type=int, default=300_000)
    ap.add_argument("--jobs", type=int, default=2)
    ap.add_argument("--rounds", type=int, default=5, help="interleaved repetitions of the throughput measurements")
    ap.add_argument("--compare-only", action="store_true",
                    help="only NET-46 vs NET-Rand vs MLP vs LSTM (same ARS, same budget) -> snn_compare.json")
    ap.add_argument("--compare-task", default="HalfCheetah-v5")
    ap.add_argument("--compare-seeds", type=int, default=2)
    ap.add_argument("--compare-steps", type=int, default=300_000)
    ap.add_argument("--perf-only", action="store_true", help="throughput, workers, network and memory only")
    ap.add_argument("--physics-floor", action="store_true",
                    help="only the MuJoCo tasks' rollouts vs bare mj_step (bench.envbatch) -> envbatch.json")
    args = ap.parse_args(argv)
    if args.physics_floor:
        from bench import envbatch

        return envbatch.main(["--seconds", "1", "--rounds", "1", "--out", "envbatch_quick"] if args.quick else [])
    if args.quick:
        args.mc_seeds, args.hc_seeds, args.hc_steps = 2, 1, 20_000

    results = {}
    graph = net46()
    if args.compare_only:
        write_results("snn_compare", compare(graph, args))
        return 0
    cheetah = get_task("HalfCheetah-v5")
    policy = SNNPolicy.from_graph(graph, *cheetah.spaces())
    results["net46"] = {"n_edges": graph.n_edges, "n_params": policy.n_params}

    # the machine is shared and its speed drifts: each round measures raw env.step right before and
    # right after the rollouts, and the ratios of the rounds are summarised (median, min, max)
    steps = 1000 if not args.quick else 200
    rounds = []
    for _ in range(args.rounds):
        raw_before = raw_env_steps_per_s("HalfCheetah-v5", 2.0)
        one = rollout_steps_per_s(policy, cheetah, workers=1, batch=64, max_steps=steps)
        raw_after = raw_env_steps_per_s("HalfCheetah-v5", 2.0)
        two = rollout_steps_per_s(policy, cheetah, workers=2, batch=64, max_steps=steps)
        rounds.append({"raw": (raw_before + raw_after) / 2, "one": one, "two": two,
                       "raw64": raw_env_steps_per_s("HalfCheetah-v5", 2.0, n_envs=64),
                       "physics": raw_physics_steps_per_s("HalfCheetah-v5", 2.0)})
    median = lambda key: float(np.median([r[key] for r in rounds]))
    spread = lambda ratios: {"median": float(np.median(ratios)), "min": float(np.min(ratios)), "max": float(np.max(ratios))}
    ratio = spread([r["one"] / r["raw"] for r in rounds])
    results["throughput"] = {"raw_env_steps_per_s": median("raw"), "ars_rollout_steps_per_s": median("one"),
                             "ratio": ratio["median"], "ratio_per_round": ratio, "target_ratio": 0.9,
                             "raw_64_envs_round_robin_steps_per_s": median("raw64"),
                             "ratio_to_64_envs": float(np.median([r["one"] / r["raw64"] for r in rounds])),
                             "raw_mj_step_steps_per_s": median("physics"),
                             "ratio_to_mj_step": float(np.median([r["one"] / r["physics"] for r in rounds])),
                             "env_batch": env_batch_name(cheetah), "rounds": args.rounds,
                             "note": "per round: rollouts vs the mean of raw env.step just before and after; medians over rounds"}
    speedup = spread([r["two"] / r["one"] for r in rounds])
    results["workers"] = {"one_worker_steps_per_s": median("one"), "two_workers_steps_per_s": median("two"),
                          "speedup": speedup["median"], "speedup_per_round": speedup, "target_speedup": 1.7,
                          "note": "2-core machine shared with other users: the speedup is noisy"}
    raw = results["throughput"]["raw_env_steps_per_s"]
    results["network"] = network_us_per_copy(policy)
    results["training_run"] = training_run_steps_per_s(policy, cheetah, raw, quick=args.quick)

    hc_protocol = Protocol(steps=args.hc_steps, eval_every=10_000, eval_episodes=10 if not args.quick else 2)
    hc_ars = cheetah.ars_for("snn")
    start = time.perf_counter()
    run = train(policy, cheetah, seed=0, protocol=Protocol(steps=min(args.hc_steps, 64_000), eval_every=32_000,
                                                         eval_episodes=2), ars=hc_ars, progress=False)
    peak_mb = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024
    results["memory"] = {"peak_rss_mb": peak_mb, "target_mb": 2048, "train_steps": run.train_steps,
                         "train_steps_per_s_with_evals": run.steps_per_s, "wall_s": time.perf_counter() - start}

    if args.perf_only:
        write_results("snn_perf" if not args.quick else "snn_perf_quick", results)
        return 0
    with tempfile.TemporaryDirectory() as cache:
        mc = score({"NET-46": graph}, task="MountainCarContinuous-v0", seeds=args.mc_seeds,
                   protocol=Protocol(steps=300_000 if not args.quick else 20_000), jobs=args.jobs, cache_dir=cache,
                   progress=False)
        finals = mc.seed_frame().final_mean.to_numpy()
        best = np.array([r.eval_mean.max() for r in mc.results[0]])
        results["mountaincar"] = {"seeds": args.mc_seeds, "steps": 300_000 if not args.quick else 20_000,
                                  "final_per_seed": finals.tolist(), "seeds_at_least_90": int((finals >= 90).sum()),
                                  "best_eval_per_seed": best.tolist(), "seeds_reaching_90": int((best >= 90).sum()),
                                  "target": ">= 90 in 10 of 10 seeds, mean >= 97", "mean": finals.mean(), "std": finals.std()}
        hc = score({"NET-46": graph}, task="HalfCheetah-v5", seeds=args.hc_seeds, protocol=hc_protocol, ars=hc_ars,
                   jobs=args.jobs, cache_dir=cache, progress=False)
        finals = hc.seed_frame().final_mean.to_numpy()
        results["halfcheetah"] = {"seeds": args.hc_seeds, "steps": args.hc_steps, "ars": asdict(hc_ars),
                                  "final_per_seed": finals.tolist(), "mean": finals.mean(), "std": finals.std(),
                                  "paper_mean": PAPER.mean, "paper_std": PAPER.std}
    write_results("snn" if not args.quick else "snn_quick", results)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
