# Fig. 3 of the LEA paper, as the paper ran it (2,000,000 steps, 5 seeds, the authors'
# training regime): LEA-P's imitation weight beta_A with one sub-optimal expert (the shipped
# zoo's DDPG finger-turn_hard expert) on dm_control finger turn_hard; DDPG without advice
# once.
# The cpu/ spec of the same name is this one scaled down to a 2-core machine.
name: fig3-beta (paper)
base:
  env_id: dm_control/finger-turn_hard-v0
  preset: authors
  total_steps: 2000000
  eval_episodes: 10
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
seeds: [0, 1, 2, 3, 4]
last_evaluations: 10
threshold: 50
