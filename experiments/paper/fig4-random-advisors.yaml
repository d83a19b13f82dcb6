# Fig. 4 of the LEA paper, as the paper ran it (2,000,000 steps, 5 seeds, the authors'
# training regime): a library of 1, 2 or 3 random advisors (uniform actions) on dm_control
# walker run.
# The cpu/ spec of the same name is this one scaled down to a 2-core machine.
name: fig4-random-advisors (paper)
base:
  env_id: dm_control/walker-run-v0
  preset: authors
  total_steps: 2000000
  eval_episodes: 10
methods: [lea-v, lea-p, none]
libraries:
  random-1: [{format: random}]
  random-2: [{format: random}, {format: random}]
  random-3: [{format: random}, {format: random}, {format: random}]
seeds: [0, 1, 2, 3, 4]
last_evaluations: 10
threshold: 100
