"""Screening of learner variants: HalfCheetah-v4, --steps (default 150k) steps, seeds 1000-1002, 2 eval episodes every steps/6.

    python experiments/learner/screen.py OUT.jsonl VARIANT [VARIANT ...] [--steps S]

VARIANT: a name in VARIANTS or names joined by "+" (kw merged, last ARS wins). OUT is a file in the
results folder (results/screen1.jsonl ...); a (variant, steps, seed) already there is skipped."""
import argparse
import sys
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent))
from common import run

from snn.tasks import ARSConfig

A = ARSConfig(8, 4, 0.02, 0.03)
VARIANTS = {
    "base": ("NET-46", A, {}),
    "mlp": ("mlp", A, {}),
    "linear": ("linear", A, {}),
    "readout_all": ("NET-46", A, {"readout": "all"}),
    "gain3": ("NET-46", A, {"output_gain": 3.0}),
    "motor_li": ("NET-46", A, {"models": {"motor": "li"}}),
    "train_bias": ("NET-46", A, {"train": ("bias",)}),
    "train_lsm": ("NET-46", A, {"train": ("leak", "sigma", "mu")}),
    "unfolds3": ("NET-46", A, {"unfolds": 3}),
    "unfolds12": ("NET-46", A, {"unfolds": 12}),
    "input3": ("NET-46", A, {"input_scale": 3.0}),
    "wnorm_none": ("NET-46", A, {"weight_norm": "none"}),
    "nocal": ("NET-46", A, {"calibrate": False}),
    "nu.1": ("NET-46", ARSConfig(8, 4, 0.02, 0.1), {}),
    "alpha.05": ("NET-46", ARSConfig(8, 4, 0.05, 0.03), {}),
    "N16b8": ("NET-46", ARSConfig(16, 8, 0.02, 0.03), {}),
    "N4b2": ("NET-46", ARSConfig(4, 2, 0.02, 0.03), {}),
    "N4b2a.05": ("NET-46", ARSConfig(4, 2, 0.05, 0.03), {}),
    "N4b4": ("NET-46", ARSConfig(4, 4, 0.02, 0.03), {}),
    "N2b1": ("NET-46", ARSConfig(2, 1, 0.02, 0.03), {}),
    "T": ("NET-46", ARSConfig(2, 2, 0.038, 0.114), {}),      # the tuned setting (tune_study.py)
    "input.3": ("NET-46", A, {"input_scale": 0.3}),
    "unfolds1": ("NET-46", A, {"unfolds": 1}),
    "N4b2nu.05": ("NET-46", ARSConfig(4, 2, 0.02, 0.05), {}),
}

def variant(name):
    if name in VARIANTS:
        return VARIANTS[name]
    # composite: "readout_all+nu.1" etc: kw merged, last ARS wins
    arch, ars, kw = "NET-46", A, {}
    for part in name.split("+"):
        a, r, k = VARIANTS[part]
        arch = a if a != "NET-46" else arch
        ars = r if r != A else ars
        kw = {**kw, **k}
    return arch, ars, kw

def main(argv=None):
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("out", help="results file, relative to the results folder")
    p.add_argument("variants", nargs="+", metavar="VARIANT", help=", ".join(VARIANTS))
    p.add_argument("--steps", type=int, default=150_000)
    a = p.parse_args(argv)
    out, names, steps = a.out, a.variants, a.steps
    task = "HalfCheetah-v4"
    for name in names:
        arch, ars, kw = variant(name)
        for seed in (1000, 1001, 1002):
            r = run(name, arch, task, seed, steps, ars, eval_episodes=2, eval_every=steps // 6, out=out, **kw)
            print(name, seed, round(r["final"], 1), round(r["auc"], 1), r["iters"], round(r["wall"], 1), flush=True)


if __name__ == "__main__":
    main()
