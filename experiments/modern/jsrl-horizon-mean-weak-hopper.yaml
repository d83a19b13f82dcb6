# JSRL's horizon from the mean of the guide's episodes, with the weak guide. With the strong
# Hopper-v5 guide, `jsrl-horizon-mean-hopper.yaml` found that starting the horizon at the mean
# of the guide's episodes (`advice.options.max_horizon: guide-mean`) ends higher than starting
# it at the task's time limit, JSRL's default (K1 held). The advice "start near the guide's
# episode length" should also be safe with a guide that is poor: from the time limit the weak
# guide (168 on the target) left its students at 0.09x TD3 (G5 did not hold), from its longest
# episode at 0.45x (J5 inconclusive). This spec runs `guide-mean` with the weak guide, beside
# TD3, JSRL from the time limit and JSRL from the weak guide's longest episode, whose runs are
# copied from docs/results/modern-advisor-quality-hopper and docs/results/modern-jsrl-horizon-hopper
# (the same configurations: the sweep checks each copied run against this spec) rather than
# trained again.
#
# Hopper-v5, today's regime: TD3, Adam 3e-4, one update per step, noise 0.1, no epsilon;
# 100,000 steps; 5 seeds.
#
# Score: a run's mean of its last 3 evaluations (10 deterministic episodes of the student
# alone). Budget: 1 new condition x 5 seeds = 5 runs of 100,000 steps. JSRL from the weak
# guide's longest episode took 902.0-1061.3 CPU-seconds a run on the 2-core AMD EPYC of model 2:
# about 1.5 CPU-hours, one process a seed.
name: modern-jsrl-horizon-mean-weak-hopper
base:
  env_id: Hopper-v5
  preset: modern
  agent.algorithm: td3
  total_steps: 100000
  eval_every: 5000
  eval_episodes: 10
methods: [none, jsrl]
libraries:
  weak: [{format: zoo, path: ddpg-Hopper-weak}]
variants:
  default: {}
  guide: {advice.options: {max_horizon: guide}}
  guide-mean: {advice.options: {max_horizon: guide-mean}}
exclude: ["none/*/guide", "none/*/guide-mean"]
seeds: [0, 1, 2, 3, 4]
last_evaluations: 3
threshold: 500
claims:
  # L1: with the weak guide, starting at the mean episode ends higher than at the time limit
  - {id: L1, kind: difference, a: jsrl/weak/guide-mean, b: jsrl/weak/default, bound: 0}
  # L2: the weak guide costs this JSRL at most 10%: 0.9x TD3 or better (G5 for it)
  - {id: L2, kind: ratio, a: jsrl/weak/guide-mean, b: none/no-advice/default, bound: 0.9}
  # L3: and it ends higher than starting at the weak guide's longest episode
  - {id: L3, kind: difference, a: jsrl/weak/guide-mean, b: jsrl/weak/guide, bound: 0}
