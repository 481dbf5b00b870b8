#!/bin/bash
# Diagnosis around the tuned ARS setting T (N=2, b=2, alpha 0.038, nu 0.114): HalfCheetah-v4, 300k, seeds 1000-1002;
# "base" = the old N=8, b=4, alpha 0.02, nu 0.03 at the same budget.
cd /work/learner
STEPS=300000 PYTHONPATH=/work/learner taskset -c 1 /work/main/.venv/bin/python experiments/learner/screen.py screen3.jsonl \
  base T T+readout_all T+train_lsm T+train_bias T+unfolds3 T+unfolds12 T+input3 T+wnorm_none T+nocal T+motor_li
