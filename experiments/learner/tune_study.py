"""Fair tuning: every architecture gets the same optuna study (snn.tuning.DEFAULT_SPACE, TPE + median
pruning), the same number of trials and the same budget per trial, on tuning seeds 1000+.

    python experiments/learner/tune_study.py TASK N_TRIALS STEPS [ARCH ...] [--round 2]

Results in results/tune_<task><suffix>.json, studies in results/tune.db (optuna's SQLite storage:
a rerun resumes each study to N_TRIALS in total, running only the missing trials)."""
import argparse
import json
import sys
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent))
from common import graph, make_policy, results_path, tune_storage

from snn.tasks import Protocol, get_task
from snn.tuning import DEFAULT_SPACE, tune

_p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
_p.add_argument("task")
_p.add_argument("n_trials", type=int)
_p.add_argument("steps", type=int)
_p.add_argument("archs", nargs="*", metavar="ARCH", default=["NET-46", "mlp", "NET-Rand", "linear"])
_p.add_argument("--round", type=int, default=1, help="HalfCheetah: 1 (N in {2, 4}) or 2 (N up to 8, two enqueued points)")
_a = _p.parse_args()
task, n_trials, steps, archs = _a.task, _a.n_trials, _a.steps, _a.archs
# round 2 (--round 2): N up to 8 and two enqueued points for every architecture -- the old default
# (N=8, b=4, alpha 0.02, nu 0.03) and round 1's winner (N=2, b=2, alpha 0.038, nu 0.114)
ROUND = _a.round
SPACE = DEFAULT_SPACE if ROUND == 1 else {**DEFAULT_SPACE, "n_directions": [2, 4, 8]}
ENQUEUE = () if ROUND == 1 else (
    {"step_size": 0.02, "noise": 0.03, "n_directions": 8, "top_fraction": 0.5},
    {"step_size": 0.038, "noise": 0.114, "n_directions": 2, "top_fraction": 1.0})
SUFFIX = "" if ROUND == 1 else f"-r{ROUND}"
SEEDS = (1000,)
if task.startswith("MountainCar"):   # sparse reward: a wider noise range; the default enqueued; cheap, so 2 seeds
    SPACE = {"step_size": (0.005, 0.2, "log"), "noise": (0.05, 1.0, "log"), "n_directions": [2, 4],
             "top_fraction": [0.5, 1.0]}
    ENQUEUE = ({"step_size": 0.02, "noise": 0.3, "n_directions": 4, "top_fraction": 0.5},)
    SEEDS, SUFFIX = (1000, 1001), "-mc"
if task.startswith("HumanoidStandup"):   # its default (Humanoid's nu 0.0075, N=b=4) is below DEFAULT_SPACE's noise
    SPACE = {"step_size": (0.005, 0.2, "log"), "noise": (0.003, 0.1, "log"), "n_directions": [2, 4, 8],
             "top_fraction": [0.5, 1.0]}
    d = get_task(task).ars_for("snn")
    ENQUEUE = ({"step_size": d.step_size, "noise": d.noise, "n_directions": d.n_directions,
                "top_fraction": d.top_directions / d.n_directions},)
    SUFFIX = "-standup"
n_params = make_policy("NET-46", task).n_params
out = results_path(f"tune_{task}{SUFFIX}.json")
results = json.loads(out.read_text()) if out.exists() else {}
for arch in archs:
    policy = graph(arch) if arch.startswith("NET") else arch
    kw = {"n_params": n_params} if arch == "mlp" else {}
    study = tune(policy, task, n_trials=n_trials, steps=steps, seeds=SEEDS, space=SPACE, enqueue=ENQUEUE,
                 storage=tune_storage(), study_name=f"{arch}-{task}-{steps}{SUFFIX}",
                 policy_kwargs=kw, protocol=Protocol(steps=steps, eval_every=steps // 6, eval_episodes=2))
    results[arch] = {"best_value": study.best_value, "best_params": study.best_params,
                     "ars": study.best_trial.user_attrs["ars"], "n_trials": len(study.trials),
                     "trials": [{"params": t.params, "value": t.value, "state": t.state.name} for t in study.trials]}
    out.write_text(json.dumps(results, indent=1))
    print(arch, results[arch]["best_value"], results[arch]["ars"], flush=True)
