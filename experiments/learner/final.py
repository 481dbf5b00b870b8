"""Report runs at the paper's protocol: 300k steps, 10 eval episodes every 10k, seeds 0-9 (or given).

    python experiments/learner/final.py TAG ARCH TASK N b alpha nu [seed ...] [--steps S] [--out FILE] [--policy-kw JSON]

One JSON line per (TAG, seed) appended to results/final.jsonl (or --out, inside the results folder);
a (TAG, TASK, steps, seed) already there is skipped, so a rerun resumes."""
import argparse
import json
import sys
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent))
from common import run

from snn.tasks import ARSConfig


def main(argv=None):
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("tag")
    p.add_argument("arch", help="NET-46, NET-Rand, mlp or linear")
    p.add_argument("task")
    p.add_argument("n", type=int, help="ARS directions N")
    p.add_argument("b", type=int, help="top directions b")
    p.add_argument("alpha", type=float, help="step size")
    p.add_argument("nu", type=float, help="noise")
    p.add_argument("seeds", type=int, nargs="*", default=list(range(10)))
    p.add_argument("--steps", type=int, default=300_000)
    p.add_argument("--out", default="final.jsonl", help="results file, relative to the results folder")
    p.add_argument("--policy-kw", default="{}", help="policy keyword arguments as JSON")
    a = p.parse_args(argv)
    kw = json.loads(a.policy_kw)
    for seed in a.seeds:
        r = run(a.tag, a.arch, a.task, seed, a.steps, ARSConfig(a.n, a.b, a.alpha, a.nu), eval_episodes=10,
                eval_every=10_000, out=a.out, **kw)
        print(a.tag, seed, round(r["final"], 1), r["iters"], round(r["wall"], 1), flush=True)


if __name__ == "__main__":
    main()
