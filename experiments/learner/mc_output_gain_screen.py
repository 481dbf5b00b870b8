import warnings
warnings.filterwarnings("ignore")
from atlas.presets import net46
from snn.scoring import score
g = net46()
for gain in (1.0, 0.3, 0.15):
    t = score({"NET-46": g}, "MountainCarContinuous-v0", seeds=[1000, 1001, 1002, 1003], cache_dir="experiments/learner/cache",
              progress=False, snn_options={"output_gain": gain})
    f = [r.final_mean for r in t.results[0]]
    print(gain, [round(x, 1) for x in f], flush=True)
