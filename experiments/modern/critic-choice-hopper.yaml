# Does the critic's choice matter? The selection check of `ablation-hopper.yaml`
# (docs/results/modern-ablation-hopper/selection.md) finds LEA-V's critic ordering the strong
# advisor's advice and the student's action at about chance at the students' own states. This
# screening runs LEA-V with eq. 5's choice at acting replaced by a uniform draw among the valid
# advice and the student's action (`advice.options.acting_choice: uniform`; eq. 6's target is
# unchanged), beside the same rule with the critic choosing, at the paper's reuse of 0.2 and at
# reuse 1. Same regime and task as the ablation: Hopper-v5, the zoo's strong advisor and the
# random advisor, TD3, Adam 3e-4, one update per step, noise 0.1, 60,000 steps, 3 seeds: a
# screening, not a verdict (no claims; the claims tool needs 5 seeds).
#
# The "critic" conditions have the configuration of the ablation's "paper" and "reuse-1": their
# committed runs are copied into this folder (the sweep checks each copied run's configuration
# against this spec) rather than trained again.
#
# Score: the mean of a run's last 3 evaluations (10 deterministic episodes of the student
# alone). Budget: 2 new conditions x 3 seeds = 6 runs of 60,000 steps, about 2 CPU-hours with
# each condition's 3 seeds stacked in one process on the 2-core AMD EPYC.
name: modern-critic-choice-hopper
base:
  env_id: Hopper-v5
  preset: modern
  agent.algorithm: td3
  total_steps: 60000
  eval_every: 5000
  eval_episodes: 10
methods: [lea-v]
libraries:
  strong: [{format: zoo, path: ddpg-Hopper-strong}]
variants:
  paper: {}
  reuse-1: {advice.reuse_prob: 1.0}
  uniform: {advice.options: {acting_choice: uniform}}
  reuse-1+uniform: {advice.reuse_prob: 1.0, advice.options: {acting_choice: uniform}}
seeds: [0, 1, 2]
last_evaluations: 3
threshold: 500
