"""Does PPO learn MountainCarContinuous-v0 with stable-baselines3's default hyperparameters?

The study's PPO rows take rl-baselines3-zoo's tuned hyperparameters (snn.sb3.ZOO_HYPERPARAMETERS);
the committed record results/ppo_sb3_defaults_mountaincar_seed0.json is the evidence why: the study's
MLP-PPO job (MountainCar, seed 0, the paper's protocol) run when the study still used SB3's defaults
scored 0.00. This reruns that job with today's code: every zoo option set back to PPO's own default
(read from PPO's constructor), no VecNormalize.

    python experiments/study/ppo_sb3_defaults.py [--seed 0] [--steps 300000] [--out FILE]

Needs the optional extra (pip install 'brain-topokit[baselines]'); one 300k-step job takes ~5 min on one
core. Writes the run's configuration and learning curve to --out (default
results/ppo_sb3_defaults_mountaincar_seed0.rerun.json next to this file; the committed record is not
touched) and prints the final and the best evaluation.
"""
from __future__ import annotations

import argparse
import inspect
import json
from pathlib import Path

HERE = Path(__file__).resolve().parent
TASK = "MountainCarContinuous-v0"


def sb3_default_options() -> dict:
    """PPO's constructor defaults for every option the zoo sets for this task, and no normalisation."""
    from stable_baselines3 import PPO

    from snn.sb3 import ZOO_HYPERPARAMETERS

    signature = inspect.signature(PPO.__init__).parameters
    options = {k: signature[k].default for k in ZOO_HYPERPARAMETERS[("ppo", TASK)] if k in signature}
    options["policy_kwargs"] = {}  # SB3's default network (None there; train_sb3 takes a dict)
    options["normalize"] = False
    return options


def main(argv=None) -> int:
    from snn.sb3 import train_sb3
    from snn.tasks import Protocol

    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--seed", type=int, default=0)
    p.add_argument("--steps", type=int, default=300_000, help="training steps (evaluation every 10k, or steps/2 if fewer)")
    p.add_argument("--out", type=Path, default=HERE / "results" / "ppo_sb3_defaults_mountaincar_seed0.rerun.json")
    a = p.parse_args(argv)
    protocol = Protocol(steps=a.steps, eval_every=min(10_000, max(1, a.steps // 2)))
    options = sb3_default_options()
    r = train_sb3("ppo", TASK, seed=a.seed, protocol=protocol, options=options)
    a.out.parent.mkdir(parents=True, exist_ok=True)
    a.out.write_text(json.dumps({"task": TASK, "seed": a.seed, "protocol": protocol.__dict__, "options": options,
                                 "final": r.final_mean, "eval_steps": r.eval_steps.tolist(),
                                 "eval_mean": r.eval_mean.tolist(), "wall_s": r.wall_s}))
    print(f"PPO, SB3 defaults, {TASK} seed {a.seed}: final {r.final_mean:.2f}, best {r.eval_mean.max():.2f}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
