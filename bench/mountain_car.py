"""MountainCarContinuous-v0 stepped by :class:`snn.envbatch.MountainCarBatch` against gymnasium's
``env.step`` (:class:`snn.envbatch.GymEnvBatch`), side by side in one run (bench/results/mountain_car.json):

- batch: the batch alone, B = 8 envs (the task's ARS default 2N), random actions in the box, every
  row reset when its episode ends;
- rollout: NET-46 ARS rollouts (``RolloutWorker.run``, B = 8, 999 steps);
- train: one seeded ``snn.train`` of NET-46 (the task's defaults, a short budget) with either batch:
  wall seconds, and whether parameters and evaluation curve are the same bits.

CPU seconds of this process (steadier than wall time on a shared machine), interleaved rounds, medians.

    python -m bench.mountain_car [--rounds 3] [--seconds 3] [--train-steps 30000]
"""

from __future__ import annotations

import argparse
import time

import numpy as np

from bench._common import write_results

TASK = "MountainCarContinuous-v0"


def _batch_rate(batch_class, seconds: float, n_envs: int = 8) -> float:
    from snn.tasks import get_task

    batch = batch_class(get_task(TASK).make)
    batch.reset(np.arange(n_envs))
    rng = np.random.default_rng(0)
    rows, steps, seed = np.arange(n_envs), 0, n_envs
    start = time.process_time()
    while time.process_time() - start < seconds:
        _, _, ended = batch.step(rows, rng.uniform(-1, 1, (n_envs, 1)))
        for i in np.flatnonzero(ended):
            batch.envs[i].reset(seed=seed)
            seed += 1
        steps += n_envs
    return steps / (time.process_time() - start)


def _with_batch(batch_class):
    """A context in which rollouts use ``batch_class`` (``snn.rollout.env_batch`` patched)."""
    import contextlib

    import snn.rollout

    @contextlib.contextmanager
    def patched():
        saved = snn.rollout.env_batch
        snn.rollout.env_batch = lambda make: batch_class(make)
        try:
            yield
        finally:
            snn.rollout.env_batch = saved
    return patched()


def _rollout_rate(policy, batch_class, seconds: float, n_envs: int = 8) -> float:
    from snn.rollout import RolloutWorker

    with _with_batch(batch_class):
        worker = RolloutWorker(policy, TASK)
    rng = np.random.default_rng(1)
    mean, std = np.zeros(policy.obs_dim), np.r_[0.5, 0.02]
    steps, start, seeds = 0, time.process_time(), np.arange(n_envs)
    while time.process_time() - start < seconds:
        params = 0.3 * rng.standard_normal((n_envs, policy.n_params))
        steps += int(worker.run(params, seeds, mean, std, max_steps=999).lengths.sum())
        seeds = seeds + n_envs
    worker.close()
    return steps / (time.process_time() - start)


def _train(graph, batch_class, steps: int) -> tuple[float, dict]:
    from snn import SNNPolicy, train
    from snn.tasks import Protocol, get_task

    task = get_task(TASK)
    with _with_batch(batch_class):
        start = time.process_time()
        result = train(SNNPolicy.from_graph(graph, *task.spaces()), TASK, seed=3,
                       protocol=Protocol(steps=steps, eval_every=steps // 3, eval_episodes=3))
        seconds = time.process_time() - start
    return seconds, {"theta": result.theta, "eval_mean": np.asarray(result.eval_mean), "obs_mean": result.obs_mean}


def main(argv=None) -> int:
    from atlas.presets import net46
    from snn import SNNPolicy
    from snn.envbatch import GymEnvBatch, MountainCarBatch
    from snn.tasks import get_task

    ap = argparse.ArgumentParser(prog="python -m bench.mountain_car")
    ap.add_argument("--rounds", type=int, default=3)
    ap.add_argument("--seconds", type=float, default=3.0)
    ap.add_argument("--train-steps", type=int, default=30_000)
    args = ap.parse_args(argv)

    graph = net46()
    policy = SNNPolicy.from_graph(graph, *get_task(TASK).spaces())
    rounds = []
    for _ in range(args.rounds):
        r = {}
        for label, cls in (("gym", GymEnvBatch), ("direct", MountainCarBatch)):
            r[f"batch_{label}"] = _batch_rate(cls, args.seconds)
            r[f"rollout_{label}"] = _rollout_rate(policy, cls, args.seconds)
        rounds.append(r)
    (gym_s, gym_run), (direct_s, direct_run) = (_train(graph, c, args.train_steps) for c in (GymEnvBatch, MountainCarBatch))
    med = {k: float(np.median([r[k] for r in rounds])) for k in rounds[0]}
    write_results("mountain_car", {
        "rounds": args.rounds, "seconds_per_measurement": args.seconds, "batch_size": 8,
        "env_steps_per_cpu_s": med,
        "speedup_batch": float(np.median([r["batch_direct"] / r["batch_gym"] for r in rounds])),
        "speedup_rollout": float(np.median([r["rollout_direct"] / r["rollout_gym"] for r in rounds])),
        "train": {"steps": args.train_steps, "cpu_s_gym": gym_s, "cpu_s_direct": direct_s,
                  "speedup": gym_s / direct_s,
                  "same_bits": all(np.array_equal(gym_run[k], direct_run[k]) for k in gym_run)},
        "note": "CPU seconds of this process; per-round ratios measured back to back, medians over rounds"})
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
