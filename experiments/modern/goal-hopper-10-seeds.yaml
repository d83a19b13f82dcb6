# A second look at the goal's first criterion, with 10 seeds. In `advisor-quality-hopper.yaml`
# (5 seeds) LEA-P with the zoo's strong Hopper-v5 advisor (return 1006 on the target) held G2
# (above 900 at the end) and G3 (500 sooner than TD3), but G1, at least 2x TD3 at 50,000
# steps, was inconclusive: 2.44 [1.73, 3.97]. LEA-P is the method of the README's main job.
# This spec runs TD3 and LEA-P at seeds 5-9 beside seeds 0-4, whose committed runs are copied
# from `advisor-quality-hopper.yaml` (same configuration; the sweep checks each copied run's
# configuration against this spec) rather than trained again, and judges the same three
# criteria on all 10 seeds.
#
# A second look at the same data is a second chance to hold: each look holds only when the
# whole 95% interval lies beyond the bound (one-sided 2.5%), so a claim held at either of the
# two looks is a false "held" with probability at most 5%. G1's 5-seed verdict stays as it was
# published; H1 does not replace it.
#
# Hopper-v5, today's regime: TD3, Adam 3e-4, one update per step, noise 0.1, no epsilon;
# 100,000 steps; 10 seeds.
#
# Score: a run's mean of its last 3 evaluations (10 deterministic episodes of the student
# alone), at the end or at the step a claim names. Budget: 2 conditions x 5 new seeds = 10 runs
# of 100,000 steps. On the 2-core AMD EPYC of model 2, LEA-P took 602.9-606.2 CPU-seconds a
# run there, and TD3 117.4-119.7 for 25,000 steps in `main-lea-p.yaml` (more per step once
# updates dominate, about 480 for 100,000): about 1.5 CPU-hours, one process a seed.
name: modern-goal-hopper-10-seeds
base:
  env_id: Hopper-v5
  preset: modern
  agent.algorithm: td3
  total_steps: 100000
  eval_every: 5000
  eval_episodes: 10
methods: [none, lea-p]
libraries:
  strong: [{format: zoo, path: ddpg-Hopper-strong}]
seeds: [0, 1, 2, 3, 4, 5, 6, 7, 8, 9]
last_evaluations: 3
threshold: 500
claims:
  # H1: at 50,000 steps, LEA-P returns at least 2x what TD3 does (G1 at 10 seeds)
  - {id: H1, kind: ratio, a: lea-p/strong/default, b: none/no-advice/default, at_step: 50000, bound: 2.0}
  # H2: by 100,000 steps it reaches the advisor's level, 900 (G2 at 10 seeds)
  - {id: H2, kind: above, a: lea-p/strong/default, bound: 900}
  # H3: it reaches 500 sooner than TD3 (G3 at 10 seeds)
  - {id: H3, kind: sooner, a: lea-p/strong/default, b: none/no-advice/default}
