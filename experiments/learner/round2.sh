#!/bin/bash
# After round 1: MountainCar report runs, the diagnosis screen, round-2 tuning, round-2 report runs.
cd /work/learner
export PYTHONPATH=/work/learner
PY="taskset -c 1 /work/main/.venv/bin/python"
$PY experiments/learner/final.py "default-N4b2" NET-46 MountainCarContinuous-v0 4 2 0.02 0.3 > experiments/learner/final_mc.log 2>&1
./experiments/learner/diag_all.sh > experiments/learner/screen3.log 2>&1
ROUND=2 $PY experiments/learner/tune_study.py HalfCheetah-v4 8 300000 NET-46 mlp NET-Rand linear > experiments/learner/tune_hc_r2.log 2>&1
for arch in NET-46 mlp NET-Rand linear; do
  args=$($PY -c "import json; a=json.load(open('experiments/learner/tune_HalfCheetah-v4-r2.json'))['$arch']['ars']; print(a['n_directions'], a['top_directions'], a['step_size'], a['noise'])")
  $PY experiments/learner/final.py "tuned-r2-$arch" $arch HalfCheetah-v4 $args >> experiments/learner/final_r2.log 2>&1
done
