#!/bin/bash
# Order by priority: round-2 report runs of NET-46 and MLP, MountainCar tuning + report, then NET-Rand/linear.
cd /work/learner
export PYTHONPATH=/work/learner
PY="taskset -c 1 /work/main/.venv/bin/python"
fin() {
  args=$($PY -c "import json; a=json.load(open('experiments/learner/tune_HalfCheetah-v4-r2.json'))['$1']['ars']; print(a['n_directions'], a['top_directions'], a['step_size'], a['noise'])")
  $PY experiments/learner/final.py "tuned-r2-$1" $1 HalfCheetah-v4 $args >> experiments/learner/final_r2.log 2>&1
}
fin NET-46
./experiments/learner/round3.sh
fin mlp
fin NET-Rand
fin linear
