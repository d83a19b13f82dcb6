# The README's main job: does advice make a student learn faster, and what does a useless
# advisor cost? A comparison in today's regime, pre-registered, that fits in 45 minutes on 2 cores.
#
# Hopper-v5, TD3, Adam 3e-4, one update per step, noise 0.1, no epsilon (`preset: modern`),
# 25,000 steps, 5 seeds a condition. Three conditions: TD3 without advice; LEA-V consulting
# its advice at every step (reuse 1, the choice of `modern/ablation-hopper.yaml` and the
# configuration that led TD3 earliest in `modern/reuse-hopper.yaml`) with the zoo's strong
# advisor (`ddpg-Hopper-strong`, 1006 on the target) beside the random advisor; the same
# LEA-V with the random advisor alone. Every configuration is `modern/reuse-hopper.yaml`'s but
# for `total_steps`, so these runs' first 25,000 steps train as its runs' would.
#
# The seeds are 5-9, which no committed run of TD3 or LEA-V on Hopper-v5 has used (only the
# learning-parity DDPG runs went past seed 4). The claims and their bounds were chosen
# from `modern/reuse-hopper.yaml`'s seeds 0-4 scored at 25,000 steps (M1 held there: 1.69
# [1.19, 3.43]; M2 inconclusive; M3 held: 1.52 [1.06, 1.85]); this spec is written and
# committed before any of its runs, so its verdicts test that reading on new seeds.
#
# Score: a run's mean of its last 3 evaluations (10 deterministic episodes of the student alone
# at 15,000, 20,000 and 25,000 steps). Budget: 15 runs of 25,000 steps, one per process, two
# at a time: about 0.8 CPU-hours (about 25 minutes of wall time) on the 2-core Intel Xeon of
# family 6, model 167, where one run trains at about 140 (LEA-V) to 160 (TD3) steps a second.
name: main (advice against TD3 on Hopper-v5, today's regime)
base:
  env_id: Hopper-v5
  preset: modern
  agent.algorithm: td3
  total_steps: 25000
  eval_every: 5000
  eval_episodes: 10
methods: [none, lea-v]
libraries:
  strong: [{format: zoo, path: ddpg-Hopper-strong}]
  random-only: []
variants:
  default: {}
  reuse-1: {advice.reuse_prob: 1.0}
exclude: ["none/*/reuse-1", "lea-v/*/default"]
seeds: [5, 6, 7, 8, 9]
last_evaluations: 3
claims:
  - id: M1
    kind: ratio
    a: lea-v/strong/reuse-1
    b: none/no-advice/default
    bound: 1.0
    text: with a strong advisor, the student learns faster than TD3 alone
  - id: M2
    kind: ratio
    a: lea-v/strong/reuse-1
    b: none/no-advice/default
    bound: 2.0
    text: at least twice TD3's return, the goal's factor, this early
  - id: M3
    kind: ratio
    a: lea-v/random-only/reuse-1
    b: none/no-advice/default
    bound: 0.9
    text: with only a useless advisor, at least 0.9x TD3
