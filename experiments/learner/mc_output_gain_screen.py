"""MountainCar readout gain screen: NET-46 at output_gain 1, 0.3 and 0.15 on tuning seeds 1000-1003
(the task's SNN default ARS, the paper's protocol; jobs through snn.scoring's cache).

    python experiments/learner/mc_output_gain_screen.py     # prints one line per gain, writes results/mc_output_gain_screen.json

The original run printed only (its numbers are in docs/learner/findings.md); a rerun also writes the JSON."""
import json
import sys
import warnings
from pathlib import Path

warnings.filterwarnings("ignore")
sys.path.insert(0, str(Path(__file__).resolve().parent))
from common import CACHE, results_path

from atlas.presets import net46
from snn.scoring import score

SEEDS = [1000, 1001, 1002, 1003]
g = net46()
out = {}
for gain in (1.0, 0.3, 0.15):
    t = score({"NET-46": g}, "MountainCarContinuous-v0", seeds=SEEDS, cache_dir=CACHE,
              progress=False, snn_options={"output_gain": gain})
    f = [r.final_mean for r in t.results[0]]
    out[str(gain)] = {"seeds": SEEDS, "final": f}
    print(gain, [round(x, 1) for x in f], flush=True)
results_path("mc_output_gain_screen.json").parent.mkdir(parents=True, exist_ok=True)
results_path("mc_output_gain_screen.json").write_text(json.dumps(out))
