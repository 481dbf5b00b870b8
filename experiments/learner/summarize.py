"""Mean ± std (ddof 1) of final and AUC per tag of a results .jsonl file, as a markdown table.

    python experiments/learner/summarize.py screen3.jsonl [final.jsonl ...]   # a name in results/, or any path"""
import collections
import json
import sys
from pathlib import Path

import numpy as np

RESULTS = Path(__file__).resolve().parent / "results"
for name in sys.argv[1:]:
    path = RESULTS / name if not Path(name).exists() and (RESULTS / name).exists() else Path(name)
    rows = collections.defaultdict(list)
    for line in open(path):
        r = json.loads(line)
        rows[(r["tag"], r["task"], r["steps"])].append(r)
    print(f"## {name}")
    print("| setting | task | steps | seeds | final mean ± std | AUC mean ± std | updates |")
    print("|---|---|---|---|---|---|---|")
    for (tag, task, steps), rs in rows.items():
        f = np.array([r["final"] for r in rs])
        a = np.array([r["auc"] for r in rs])
        sd = lambda x: x.std(ddof=1) if len(x) > 1 else float("nan")
        seeds = sorted(r["seed"] for r in rs)
        print(f"| {tag} | {task} | {steps} | {seeds[0]}-{seeds[-1]} (n={len(rs)}) | {f.mean():.1f} ± {sd(f):.1f} | {a.mean():.1f} ± {sd(a):.1f} | {rs[0]['iters']} |")
