# Fig. 3 of the LEA paper at the scale of a 2-core machine: LEA-P's imitation weight beta_A
# with one sub-optimal expert (the shipped zoo's DDPG finger-turn_hard expert) on dm_control
# finger turn_hard; DDPG without advice once.
# Scaled down from experiments/paper/fig3-beta.yaml: 100,000 steps instead of 2,000,000,
# 3 seeds instead of 5, 5 evaluation episodes instead of 10.
name: fig3-beta (cpu)
base:
  env_id: dm_control/finger-turn_hard-v0
  preset: authors
  total_steps: 100000
  eval_episodes: 5
methods: [lea-p, none]
libraries:
  expert: [{format: zoo, path: ddpg-finger-turn_hard-expert}]
variants:
  beta=0: {advice.options.beta_a: 0.0}
  beta=1: {advice.options.beta_a: 1.0}
  beta=10: {advice.options.beta_a: 10.0}
  beta=100: {advice.options.beta_a: 100.0}
  beta=1000: {advice.options.beta_a: 1000.0}
exclude: ["none/*/beta=1*"]
seeds: [0, 1, 2]
last_evaluations: 3
threshold: 50
