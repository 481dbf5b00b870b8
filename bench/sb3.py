"""Benchmark of the LSTM-PPO learner (results: bench/results/sb3.json).

sb3-contrib's ``RecurrentPPO`` training with its own ``MlpLstmPolicy`` against
:class:`snn.recurrent_policy.SequenceLstmPolicy` (whole-sequence LSTM passes), side by side in one
run: the same task, rl-baselines3-zoo hyperparameters (:func:`snn.sb3.sb3_options`, one environment,
no normalisation wrapper), seed and number of rollouts, in alternating order over ``--rounds``
rounds. Reports the seconds per 1k training steps of each (the median over rounds), the ratio
library / sequence per round (target: >= 1.3 on HalfCheetah-v4, where most minibatches hold an episode
start), and what a 300k-step training run would take at that speed (evaluations not counted).

    python -m bench.sb3 [--tasks TASK ...] [--rollouts N] [--rounds N]
"""

from __future__ import annotations

import argparse
import time

import numpy as np

from bench._common import write_results

TASKS = ("MountainCarContinuous-v0", "HalfCheetah-v4", "HumanoidStandup-v4")


def learn_seconds(task: str, policy, rollouts: int, seed: int = 0) -> tuple[float, int]:
    """Seconds of ``RecurrentPPO.learn`` over ``rollouts`` rollouts of ``task``, and the steps trained."""
    import gymnasium as gym

    from snn.sb3 import build_model, sb3_options
    from snn.tasks import get_task

    options = sb3_options("recurrent-ppo", get_task(task))
    options.pop("normalize", None)
    env = gym.wrappers.TimeLimit(gym.make(task).unwrapped, 1000)
    model = build_model("recurrent-ppo", env, seed, options, policy=policy)
    steps = rollouts * model.n_steps
    start = time.perf_counter()
    model.learn(steps)
    seconds = time.perf_counter() - start
    env.close()
    return seconds, steps


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(prog="python -m bench.sb3", description=__doc__.split("\n\n")[0])
    parser.add_argument("--tasks", nargs="+", default=list(TASKS), help=f"gymnasium ids (default {' '.join(TASKS)})")
    parser.add_argument("--rollouts", type=int, default=2, help="rollouts per timing (default 2)")
    parser.add_argument("--rounds", type=int, default=2, help="alternating rounds (default 2)")
    args = parser.parse_args(argv)
    from snn.recurrent_policy import SequenceLstmPolicy

    variants = {"library": "MlpLstmPolicy", "sequence": SequenceLstmPolicy}
    results = {}
    for task in args.tasks:
        per_k = {name: [] for name in variants}
        for r in range(args.rounds):
            order = list(variants) if r % 2 == 0 else list(variants)[::-1]
            for name in order:
                seconds, steps = learn_seconds(task, variants[name], args.rollouts)
                per_k[name].append(1000 * seconds / steps)
        ratios = [lib / seq for lib, seq in zip(per_k["library"], per_k["sequence"])]
        results[task] = {"steps_per_timing": steps, "s_per_1k_steps": {k: float(np.median(v)) for k, v in per_k.items()},
                         "rounds_s_per_1k_steps": per_k, "ratio_library_over_sequence": float(np.median(ratios)),
                         "ratio_per_round": ratios,
                         "train_300k_hours": {k: float(np.median(v)) * 300 / 3600 for k, v in per_k.items()}}
    write_results("sb3", {"what": "RecurrentPPO.learn, sb3-contrib's MlpLstmPolicy vs snn.recurrent_policy."
                          "SequenceLstmPolicy, side by side", "rollouts": args.rollouts, "rounds": args.rounds,
                          "tasks": results})
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
