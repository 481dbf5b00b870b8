import json, warnings
warnings.filterwarnings("ignore")
import numpy as np
from atlas.presets import net46
from snn.scoring import score
t = score({"NET-46": net46()}, "MountainCarContinuous-v0", seeds=range(10), cache_dir="experiments/learner/cache", progress=False,
          snn_options={"output_gain": 0.3})
f = np.array([r.final_mean for r in t.results[0]])
print("gain 0.3 seeds 0-9", np.round(f, 2).tolist(), f.mean(), f.std(ddof=1), (f >= 90).sum(), flush=True)
json.dump({"final": f.tolist()}, open("experiments/learner/mc_output_gain.json", "w"))
