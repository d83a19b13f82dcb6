# Fig. 4 of the LEA paper at the scale of a 2-core machine: a library of 1, 2 or 3 random
# advisors (uniform actions) on dm_control walker run.
# Scaled down from experiments/paper/fig4-random-advisors.yaml: 100,000 steps instead of
# 2,000,000, 3 seeds instead of 5, 5 evaluation episodes instead of 10.
name: fig4-random-advisors (cpu)
base:
  env_id: dm_control/walker-run-v0
  preset: authors
  total_steps: 100000
  eval_episodes: 5
methods: [lea-v, lea-p, none]
libraries:
  random-1: [{format: random}]
  random-2: [{format: random}, {format: random}]
  random-3: [{format: random}, {format: random}, {format: random}]
seeds: [0, 1, 2]
last_evaluations: 3
threshold: 100
