"""Report runs at the paper's protocol: 300k steps, 10 eval episodes every 10k, seeds 0-9 (or given).
Usage: final.py TAG ARCH TASK N b alpha nu [seeds...]  (policy keyword args via env POLICY_KW as JSON)"""
import json, os, sys
sys.path.insert(0, __file__.rsplit("/", 1)[0])
from common import run
from snn.tasks import ARSConfig

tag, arch, task = sys.argv[1:4]
n, b, alpha, nu = int(sys.argv[4]), int(sys.argv[5]), float(sys.argv[6]), float(sys.argv[7])
seeds = [int(s) for s in sys.argv[8:]] or list(range(10))
kw = json.loads(os.environ.get("POLICY_KW", "{}"))
steps = int(os.environ.get("STEPS", 300_000))
for seed in seeds:
    r = run(tag, arch, task, seed, steps, ARSConfig(n, b, alpha, nu), eval_episodes=10, eval_every=10_000,
            out=os.environ.get("OUT", "final.jsonl"), **kw)
    print(tag, seed, round(r["final"], 1), r["iters"], round(r["wall"], 1), flush=True)
