#!/bin/bash
# MountainCar: tune all four architectures (same space, trials, budget; seeds 1000-1001), report on seeds 0-9.
cd /work/learner
export PYTHONPATH=/work/learner
PY="taskset -c 1 /work/main/.venv/bin/python"
$PY experiments/learner/tune_study.py MountainCarContinuous-v0 8 300000 NET-46 mlp NET-Rand linear > experiments/learner/tune_mc.log 2>&1
for arch in NET-46 mlp NET-Rand linear; do
  args=$($PY -c "import json; a=json.load(open('experiments/learner/tune_MountainCarContinuous-v0-mc.json'))['$arch']['ars']; print(a['n_directions'], a['top_directions'], a['step_size'], a['noise'])")
  $PY experiments/learner/final.py "tuned-mc-$arch" $arch MountainCarContinuous-v0 $args >> experiments/learner/final_mc_tuned.log 2>&1
done
