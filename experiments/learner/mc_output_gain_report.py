"""MountainCar readout gain 0.3 on the report seeds 0-9 (NET-46, the task's SNN default ARS, the paper's
protocol; jobs through snn.scoring's cache): the check that rejected it (docs/learner/findings.md).

    python experiments/learner/mc_output_gain_report.py     # writes results/mc_output_gain.json"""
import json
import sys
import warnings
from pathlib import Path

warnings.filterwarnings("ignore")
sys.path.insert(0, str(Path(__file__).resolve().parent))
import numpy as np
from common import CACHE, results_path

from atlas.presets import net46
from snn.scoring import score

t = score({"NET-46": net46()}, "MountainCarContinuous-v0", seeds=range(10), cache_dir=CACHE, progress=False,
          snn_options={"output_gain": 0.3})
f = np.array([r.final_mean for r in t.results[0]])
print("gain 0.3 seeds 0-9", np.round(f, 2).tolist(), f.mean(), f.std(ddof=1), (f >= 90).sum(), flush=True)
results_path("mc_output_gain.json").parent.mkdir(parents=True, exist_ok=True)
with open(results_path("mc_output_gain.json"), "w") as fh:
    json.dump({"final": f.tolist()}, fh)
