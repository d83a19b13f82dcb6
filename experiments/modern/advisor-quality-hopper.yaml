# Advisor quality in today's training regime: does advice make TD3 learn Hopper-v5 sooner, and
# what does a useless advisor cost? One advisor from the shipped zoo (DDPG trained on Hopper-v5
# itself): strong (return 1006 on the target), weak (168), or none but the random advisor.
# TD3, Adam 3e-4, one update per step, exploration noise 0.1, no epsilon (preset: modern);
# the random advisor is in every guided library (sec. 3.6 of the paper), so "random-only" is
# the library that holds nothing else. RPL and JSRL follow one real advisor: they do not run on
# random-only.
#
# Score: a run's mean of its last 3 evaluations (10 deterministic episodes of the student
# alone each), at the end or at the step a claim names. Claims are pre-registered below; the
# claims tool reads them from the sweep folder's recorded spec. A claim needs 5 seeds a side.
#
# Budget: 14 conditions (TD3 once; each other method on each library, but RPL and JSRL not on
# random-only) x 5 seeds = 70 runs of 100,000 steps; at about 10 CPU-minutes a run (TD3 on 2
# cores of an AMD EPYC), about 12 CPU-hours, finished across several sittings (advice-gym
# sweep resumes). (This count was first written as 17 conditions and 85 runs; the grid above
# was always these 70.)
name: modern-advisor-quality-hopper
base:
  env_id: Hopper-v5
  preset: modern
  agent.algorithm: td3
  total_steps: 100000
  eval_every: 5000
  eval_episodes: 10
methods: [none, lea-v, ibrl, lea-p, rpl, jsrl]
libraries:
  strong: [{format: zoo, path: ddpg-Hopper-strong}]
  random-only: []
  weak: [{format: zoo, path: ddpg-Hopper-weak}]
exclude: ["rpl/random-only/*", "jsrl/random-only/*"]
seeds: [0, 1, 2, 3, 4]
last_evaluations: 3
threshold: 500
claims:
  # the goal: a strong advisor pays
  - {id: G1, kind: ratio, a: lea-v/strong/default, b: none/no-advice/default, at_step: 50000, bound: 2.0}
  - {id: G1, kind: ratio, a: ibrl/strong/default, b: none/no-advice/default, at_step: 50000, bound: 2.0}
  - {id: G1, kind: ratio, a: lea-p/strong/default, b: none/no-advice/default, at_step: 50000, bound: 2.0}
  - {id: G1, kind: ratio, a: rpl/strong/default, b: none/no-advice/default, at_step: 50000, bound: 2.0}
  - {id: G1, kind: ratio, a: jsrl/strong/default, b: none/no-advice/default, at_step: 50000, bound: 2.0}
  - {id: G2, kind: above, a: lea-v/strong/default, bound: 900}
  - {id: G2, kind: above, a: ibrl/strong/default, bound: 900}
  - {id: G2, kind: above, a: lea-p/strong/default, bound: 900}
  - {id: G2, kind: above, a: rpl/strong/default, bound: 900}
  - {id: G2, kind: above, a: jsrl/strong/default, bound: 900}
  - {id: G3, kind: sooner, a: lea-v/strong/default, b: none/no-advice/default}
  - {id: G3, kind: sooner, a: ibrl/strong/default, b: none/no-advice/default}
  - {id: G3, kind: sooner, a: lea-p/strong/default, b: none/no-advice/default}
  - {id: G3, kind: sooner, a: rpl/strong/default, b: none/no-advice/default}
  - {id: G3, kind: sooner, a: jsrl/strong/default, b: none/no-advice/default}
  # what useless or weak advice costs: at least 0.9x TD3 at the end
  - {id: G4, kind: ratio, a: lea-v/random-only/default, b: none/no-advice/default, bound: 0.9}
  - {id: G4, kind: ratio, a: ibrl/random-only/default, b: none/no-advice/default, bound: 0.9}
  - {id: G4, kind: ratio, a: lea-p/random-only/default, b: none/no-advice/default, bound: 0.9}
  - {id: G5, kind: ratio, a: lea-v/weak/default, b: none/no-advice/default, bound: 0.9}
  - {id: G5, kind: ratio, a: ibrl/weak/default, b: none/no-advice/default, bound: 0.9}
  - {id: G5, kind: ratio, a: lea-p/weak/default, b: none/no-advice/default, bound: 0.9}
  - {id: G5, kind: ratio, a: rpl/weak/default, b: none/no-advice/default, bound: 0.9}
  - {id: G5, kind: ratio, a: jsrl/weak/default, b: none/no-advice/default, bound: 0.9}
