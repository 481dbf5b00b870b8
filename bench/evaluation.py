"""What a study job's evaluations cost beside its training, side by side in one run (results:
bench/results/evaluation.json). Target (issue 31): evaluation <= 0.5x training time on HumanoidStandup-v4.

Per task (default HumanoidStandup-v4), interleaved rounds on one core of NET-46 at the task's ARS
default (B = 2N): a training batch (B perturbed copies, :meth:`snn.Evaluator.run`, 1000-step limit)
and an evaluation (the paper's 10 noise-free episodes of one policy, in lockstep, the same call). A
study job (the paper's protocol: 300k steps, 10 episodes every 10k) plays ``iterations`` training
batches and ``evaluations`` evaluations (:func:`schedule`, for episodes that run to the limit, as
HumanoidStandup's always do), so its evaluation / training time is
``evaluations x t_eval / (iterations x t_train)``; also given as the step count alone.

Measured (bench/results/evaluation.json, 2-core machine shared with two tuning processes, CPU time):
1.08x (rounds 0.81-1.19); the step count alone is 1.02x (31 evaluations x 10 episodes against 38
iterations x 8 episodes, all 1000 steps). An evaluation step costs what a training step costs: the
policy of all copies is already one call (lockstep) and physics is ~89% of a HumanoidStandup step.
So the 0.5x target is out of reach under the paper's schedule: it needs at most half the evaluation
steps, i.e. a lighter schedule during training (e.g. 4 episodes at the intermediate evaluations and
the paper's 10 at the end: 0.43x), which Table 1 does not use since the paper's schedule is the one
its curves and AUC reproduce.

    python -m bench.evaluation [--rounds R] [--tasks ...] [--out NAME]
"""

from __future__ import annotations

import argparse
import time

import numpy as np

from bench._common import write_results

STEPS, EVAL_EVERY, EVAL_EPISODES, EPISODE = 300_000, 10_000, 10, 1000


def schedule(batch: int, steps: int = STEPS, eval_every: int = EVAL_EVERY, episode: int = EPISODE) -> tuple[int, int]:
    """(training iterations, evaluations) of :func:`snn.train`'s loop when every episode runs ``episode``
    steps: one evaluation before training, one after each iteration that crosses a multiple of
    ``eval_every``, and one at the end."""
    done, iterations, evaluations = 0, 0, 1
    while done < steps:
        before, done, iterations = done, done + batch * episode, iterations + 1
        evaluations += done // eval_every > before // eval_every or done >= steps
    return iterations, evaluations


def timed(fn, *args, **kwargs) -> tuple[float, object]:
    """(CPU seconds of this process, the result) of ``fn(*args, **kwargs)``: on a shared machine CPU
    time is steadier than wall time."""
    start = time.process_time()
    result = fn(*args, **kwargs)
    return time.process_time() - start, result


def measure(task_name: str, rounds: int) -> dict:
    from atlas import presets
    from snn import SNNPolicy
    from snn.evaluator import Evaluator
    from snn.tasks import get_task

    task = get_task(task_name)
    policy = SNNPolicy.from_graph(presets.preset("NET-46"), *task.spaces())
    batch = 2 * task.ars_for("snn").n_directions
    rng = np.random.default_rng(0)
    theta = policy.init_params(0)
    mean, std = np.zeros(policy.obs_dim), np.ones(policy.obs_dim)
    evaluator = Evaluator(policy, task)
    evaluator.run(theta[None], [0], mean, std, max_steps=5)   # make the environments
    train_s, eval_s, lengths = [], [], []
    try:
        for r in range(rounds):
            params = theta + task.ars_for("snn").noise * rng.standard_normal((batch, policy.n_params))
            cpu, out = timed(evaluator.run, params, np.arange(batch) + r * batch, mean, std, max_steps=EPISODE)
            train_s.append(cpu)
            lengths.append(float(out.lengths.mean()))
            cpu, _ = timed(evaluator.run, np.repeat(theta[None], EVAL_EPISODES, 0), np.arange(EVAL_EPISODES) + 10**6,
                           mean, std, max_steps=EPISODE)
            eval_s.append(cpu)
    finally:
        evaluator.close()
    iterations, evaluations = schedule(batch)
    ratios = [evaluations * e / (iterations * t) for e, t in zip(eval_s, train_s)]
    return {"batch": batch, "iterations": iterations, "evaluations": evaluations,
            "training_episode_length": float(np.mean(lengths)), "train_batch_cpu_s": train_s, "evaluation_cpu_s": eval_s,
            "eval_over_train_steps": evaluations * EVAL_EPISODES / (iterations * batch),
            "eval_over_train_time": float(np.median(ratios)), "eval_over_train_time_rounds": ratios, "target": 0.5}


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--rounds", type=int, default=3)
    ap.add_argument("--tasks", nargs="+", default=["HumanoidStandup-v4"])
    ap.add_argument("--out", default="evaluation")
    args = ap.parse_args(argv)
    write_results(args.out, {"protocol": {"steps": STEPS, "eval_every": EVAL_EVERY, "eval_episodes": EVAL_EPISODES},
                             "tasks": {t: measure(t, args.rounds) for t in args.tasks}})
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
