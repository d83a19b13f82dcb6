# Where should JSRL's horizon start? JSRL's curriculum starts h at the guide's own episode
# length. In `advisor-quality-hopper.yaml` h started at the task's time limit (1000), the
# library's default. Both of the zoo's Hopper-v5 guides fall long before that: the strong one
# after about 350 steps (73 episodes in the first 10,000 steps of its JSRL runs), the weak one
# after about 83. While h stays above a guide's episode, the guide acts every step and the
# student none. There JSRL did not hold G1 or G2 with the strong guide (G2: 169.0 [68.9, 335.4]
# against 900), and with the weak guide its students ended near 0. This spec runs JSRL with
# `advice.options.max_horizon: guide` (h starts at the guide's longest episode at the first
# evaluation) beside the runs it is compared with: TD3 and JSRL from the time limit, copied from
# docs/results/modern-advisor-quality-hopper (the same configuration: the sweep checks each
# copied run against this spec) rather than trained again.
#
# Hopper-v5, today's regime: TD3, Adam 3e-4, one update per step, noise 0.1, no epsilon;
# 100,000 steps; 5 seeds.
#
# Score: a run's mean of its last 3 evaluations (10 deterministic episodes of the student
# alone), at the end or at the step a claim names. Budget: 2 new conditions x 5 seeds = 10 runs
# of 100,000 steps. JSRL from the time limit took 920.3 and 931.9 CPU-seconds a run with the
# weak guide on the 2-core AMD EPYC of model 2: about 2.6 CPU-hours, one process a seed.
name: modern-jsrl-horizon-hopper
base:
  env_id: Hopper-v5
  preset: modern
  agent.algorithm: td3
  total_steps: 100000
  eval_every: 5000
  eval_episodes: 10
methods: [none, jsrl]
libraries:
  strong: [{format: zoo, path: ddpg-Hopper-strong}]
  weak: [{format: zoo, path: ddpg-Hopper-weak}]
variants:
  default: {}
  guide: {advice.options: {max_horizon: guide}}
exclude: ["none/*/guide"]
seeds: [0, 1, 2, 3, 4]
last_evaluations: 3
threshold: 500
claims:
  # J1, J2: starting at the guide's episode length ends higher than starting at the time limit
  - {id: J1, kind: difference, a: jsrl/strong/guide, b: jsrl/strong/default, bound: 0}
  - {id: J2, kind: difference, a: jsrl/weak/guide, b: jsrl/weak/default, bound: 0}
  # J3: from there, the strong guide doubles TD3's return at 50,000 steps (G1 for this JSRL)
  - {id: J3, kind: ratio, a: jsrl/strong/guide, b: none/no-advice/default, at_step: 50000, bound: 2.0}
  # J4: and takes the student to the strong guide's level, 900 (G2 for this JSRL)
  - {id: J4, kind: above, a: jsrl/strong/guide, bound: 900}
  # J5: the weak guide costs at most 10%: 0.9x TD3 or better (G5 for this JSRL)
  - {id: J5, kind: ratio, a: jsrl/weak/guide, b: none/no-advice/default, bound: 0.9}
