#!/bin/bash
# Report runs (seeds 0-9, paper protocol) of each architecture at its tuned ARS setting, then MountainCar.
cd /work/learner
export PYTHONPATH=/work/learner
PY="taskset -c 1 /work/main/.venv/bin/python"
for arch in NET-46 mlp NET-Rand linear; do
  args=$($PY -c "import json; a=json.load(open('experiments/learner/tune_HalfCheetah-v4.json'))['$arch']['ars']; print(a['n_directions'], a['top_directions'], a['step_size'], a['noise'])")
  $PY experiments/learner/final.py "tuned-$arch" $arch HalfCheetah-v4 $args
done
# MountainCar: the new default N=4, b=2, alpha 0.02, nu 0.3 (was N=8: 18.8 updates in 300k)
$PY experiments/learner/final.py "default-N4b2" NET-46 MountainCarContinuous-v0 4 2 0.02 0.3
