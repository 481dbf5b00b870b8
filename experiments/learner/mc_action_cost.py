"""Where MountainCar's points go: the Table 1 rows' trained policies (docs/study/jobs, the current
defaults, seeds 0-9) played for 10 noise-free episodes each on fresh reset seeds (10000-10009), with
the steps to the flag and the action cost 0.1 * sum(a^2) that gymnasium subtracts from the flag's 100
(docs/learner/findings.md, "Is 97 reachable on MountainCar?").

    python experiments/learner/mc_action_cost.py     # writes results/mc_action_cost.json"""
import json
import sys
import warnings
from pathlib import Path

warnings.filterwarnings("ignore")
sys.path.insert(0, str(Path(__file__).resolve().parent))
import numpy as np
from common import results_path

from brain_topokit.study.efficiency import record_policy
from brain_topokit.study.grid import paper_grid
from brain_topokit.study.run import current_records
from snn.rollout import RolloutWorker

ROWS = ("NET-46", "NET-31", "NET-49", "NET-Rand", "MLP-ARS", "LSTM-ARS")
EPISODES, FIRST_SEED, LIMIT = 10, 10_000, 999
STUDY = Path(__file__).resolve().parents[2] / "docs" / "study"


def played(trained, task):
    """(returns, lengths, per-episode actions) of EPISODES lockstep episodes of a trained policy."""
    worker = RolloutWorker(trained.policy, task)
    log, step = [], worker.envs.step
    worker.envs.step = lambda rows, actions: log.append((np.array(rows), np.array(actions))) or step(rows, actions)
    out = worker.run(np.tile(trained.theta, (EPISODES, 1)), np.arange(EPISODES) + FIRST_SEED, trained.obs_mean,
                     trained.obs_std, max_steps=LIMIT)
    worker.close()
    actions = [np.concatenate([a[r == b] for r, a in log if (r == b).any()]) for b in range(EPISODES)]
    return out.returns, out.lengths, actions


grid = paper_grid(seeds=10, tasks=["MountainCarContinuous"], architectures=list(ROWS))
records, _ = current_records(grid, STUDY)
result = {}
for row in ROWS:
    jobs = sorted((job for job in records if job.architecture == row and records[job].status == "done"),
                  key=lambda job: job.seed)
    per_job = []
    for job in jobs:
        returns, lengths, actions = played(record_policy(records[job], grid), job.task)
        every = np.concatenate(actions)
        per_job.append({"seed": job.seed, "reward": float(returns.mean()), "steps": float(lengths.mean()),
                        "action_cost": float(np.mean([0.1 * np.sum(a ** 2) for a in actions])),
                        "mean_abs_action": float(np.abs(every).mean()), "reached": int((lengths < LIMIT).sum())})
    result[row] = per_job
    means = {k: round(float(np.mean([j[k] for j in per_job])), 2) for k in ("reward", "steps", "action_cost", "mean_abs_action")}
    print(row, means, "flag reached", sum(j["reached"] for j in per_job), "of", EPISODES * len(per_job), flush=True)
with open(results_path("mc_action_cost.json"), "w") as fh:
    json.dump(result, fh, indent=1)
