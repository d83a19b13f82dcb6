# JSRL's horizon from the mean of the guide's episodes. In `jsrl-horizon-hopper.yaml` the
# horizon started at the strong Hopper-v5 guide's longest episode at the first evaluation
# (`advice.options.max_horizon: guide`): 666-1000 steps, about twice its typical episode of
# about 350. Four of its five students acted on 0.6-3.6% of the training steps after the
# warm-up, and it met none of J3 and J4. A JSRL implementation on CORL's IQL starts the horizon
# at the mean over the guide's evaluation episodes of the steps each reached. This spec runs
# that start (`max_horizon: guide-mean`) with the strong guide, beside TD3, JSRL from the time
# limit and JSRL from the guide's longest episode, whose runs are copied from
# docs/results/modern-advisor-quality-hopper and docs/results/modern-jsrl-horizon-hopper (the
# same configurations: the sweep checks each copied run against this spec) rather than trained
# again.
#
# Hopper-v5, today's regime: TD3, Adam 3e-4, one update per step, noise 0.1, no epsilon;
# 100,000 steps; 5 seeds.
#
# Score: a run's mean of its last 3 evaluations (10 deterministic episodes of the student
# alone), at the end or at the step a claim names. Budget: 1 new condition x 5 seeds = 5 runs
# of 100,000 steps. JSRL from the guide's longest episode took 797.1-1025.6 CPU-seconds a run
# with the strong guide on the 2-core AMD EPYC of model 2: about 1.4 CPU-hours, one process a
# seed.
name: modern-jsrl-horizon-mean-hopper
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
variants:
  default: {}
  guide: {advice.options: {max_horizon: guide}}
  guide-mean: {advice.options: {max_horizon: guide-mean}}
exclude: ["none/*/guide", "none/*/guide-mean"]
seeds: [0, 1, 2, 3, 4]
last_evaluations: 3
threshold: 500
claims:
  # K1: starting at the mean episode ends higher than starting at the time limit
  - {id: K1, kind: difference, a: jsrl/strong/guide-mean, b: jsrl/strong/default, bound: 0}
  # K2: and higher than starting at the longest episode
  - {id: K2, kind: difference, a: jsrl/strong/guide-mean, b: jsrl/strong/guide, bound: 0}
  # K3: from there, the strong guide doubles TD3's return at 50,000 steps (G1 for this JSRL)
  - {id: K3, kind: ratio, a: jsrl/strong/guide-mean, b: none/no-advice/default, at_step: 50000, bound: 2.0}
  # K4: and takes the student to the strong guide's level, 900 (G2 for this JSRL)
  - {id: K4, kind: above, a: jsrl/strong/guide-mean, bound: 900}
