# Does consulting the advice at every step pay, judged at 5 seeds? In the 3-seed screening of
# `ablation-hopper.yaml` (60,000 steps), LEA-V with reuse probability 1 ended at 772.9 [619.5,
# 1016.8] against 321.8 [269.6, 378.5] for the paper's reuse of 0.2 (ranges of the seeds; no
# verdict). This spec is written and committed while two of the ablation's six variants (soft
# selection and reuse 1 + commitment 1 + pessimistic) are still training: it states its claims
# before any of its runs and before the ablation's rule of choice has been applied. Where that
# rule chooses reuse 1, these runs are the goal's "best" condition on Hopper-v5; where it
# chooses another variant, this spec still stands as the 5-seed test of reuse 1.
#
# Regime and task as `advisor-quality-hopper.yaml`: Hopper-v5, TD3, Adam 3e-4, one update per
# step, noise 0.1, no epsilon, 100,000 steps, 5 seeds; the zoo's strong advisor (1006 on the
# target) beside the random advisor, or the random advisor alone. The "default" conditions (TD3,
# and LEA-V with the paper's rule) are that spec's, with the same configuration: their
# committed runs are copied into this folder (the sweep checks each copied run's configuration
# against this spec) rather than trained again.
#
# Score: a run's mean of its last 3 evaluations (10 deterministic episodes of the student alone
# each), at the end or at the step a claim names. Budget: 2 new conditions x 5 seeds = 10 LEA-V
# runs of 100,000 steps, each condition's 5 seeds stacked in one process: about 3 CPU-hours on
# the 2-core Intel Xeon of family 6, model 167.
name: modern-reuse-hopper
base:
  env_id: Hopper-v5
  preset: modern
  agent.algorithm: td3
  total_steps: 100000
  eval_every: 5000
  eval_episodes: 10
methods: [none, lea-v]
libraries:
  strong: [{format: zoo, path: ddpg-Hopper-strong}]
  random-only: []
variants:
  default: {}
  reuse-1: {advice.reuse_prob: 1.0}
exclude: ["none/*/reuse-1"]
seeds: [0, 1, 2, 3, 4]
last_evaluations: 3
threshold: 500
claims:
  # the goal, for reuse 1 with the strong advisor: 2x TD3 at 50,000 steps, above 900 at the
  # end, 500 sooner than TD3
  - {id: R1, kind: ratio, a: lea-v/strong/reuse-1, b: none/no-advice/default, at_step: 50000, bound: 2.0}
  - {id: R2, kind: above, a: lea-v/strong/reuse-1, bound: 900}
  - {id: R3, kind: sooner, a: lea-v/strong/reuse-1, b: none/no-advice/default}
  # with only the random advisor, at least 0.9x TD3 at the end
  - {id: R4, kind: ratio, a: lea-v/random-only/reuse-1, b: none/no-advice/default, bound: 0.9}
  # reuse 1 beats the paper's reuse of 0.2 with the strong advisor: at 50,000 steps, at the
  # end, and to 500
  - {id: R5, kind: ratio, a: lea-v/strong/reuse-1, b: lea-v/strong/default, at_step: 50000, bound: 1.0}
  - {id: R5, kind: ratio, a: lea-v/strong/reuse-1, b: lea-v/strong/default, bound: 1.0}
  - {id: R5, kind: sooner, a: lea-v/strong/reuse-1, b: lea-v/strong/default}
