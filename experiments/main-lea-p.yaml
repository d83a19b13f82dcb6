# The README's main job: does advice make a student learn faster, and what does a useless
# advisor cost? The best advice method of `modern/advisor-quality-hopper.yaml` against TD3,
# in today's regime, pre-registered, on seeds no committed run has used.
#
# Hopper-v5, TD3, Adam 3e-4, one update per step, noise 0.1, no epsilon (`preset: modern`),
# 25,000 steps, 5 seeds a condition. Three conditions: TD3 without advice; LEA-P at its
# defaults (eq. 5 acting with reuse 0.2 and commitment 5, TD3's own target, the imitation of
# the best-ranked advice in the actor's loss) with the zoo's strong advisor
# (`ddpg-Hopper-strong`, 1006 on the target) beside the random advisor; the same LEA-P with the
# random advisor alone. Every configuration is `modern/advisor-quality-hopper.yaml`'s but for
# `total_steps`, so these runs' 25,000 steps train as the first 25,000 of its runs would.
# LEA-P is the method there whose students ran furthest ahead of TD3 with the strong advisor:
# at 100,000 steps IQM 1723.6 [1542.9, 1782.4] (G2 held) against TD3's 333.2, and 2.44 [1.73,
# 3.97] times TD3 at 50,000 steps (G1 inconclusive), on its seeds 0-4.
#
# The seeds are 10-14, which no committed run on Hopper-v5 has used (the earlier main job,
# `main.yaml`, ran 5-9). The claims and their bounds are those of `main.yaml`, read on
# `modern/advisor-quality-hopper.yaml`'s seeds 0-4 scored at 25,000 steps: M1 held there
# (1.87 [1.34, 2.41]), M2 inconclusive (the same interval), M3 held (1.62 [1.06, 1.98]).
# This spec is written and committed before any of its runs, so its verdicts test that reading
# on new seeds.
#
# Score: a run's mean of its last 3 evaluations (10 deterministic episodes of the student alone
# at 15,000, 20,000 and 25,000 steps). Budget: 15 runs of 25,000 steps, one per process, two
# at a time: about 0.5 CPU-hours (about 16 minutes of wall time) on the 2-core AMD EPYC of
# model 2, where LEA-P trains Hopper-v5 at about 175 steps a second, alone in its process.
name: main-lea-p (LEA-P against TD3 on Hopper-v5, today's regime)
base:
  env_id: Hopper-v5
  preset: modern
  agent.algorithm: td3
  total_steps: 25000
  eval_every: 5000
  eval_episodes: 10
methods: [none, lea-p]
libraries:
  strong: [{format: zoo, path: ddpg-Hopper-strong}]
  random-only: []
seeds: [10, 11, 12, 13, 14]
last_evaluations: 3
claims:
  - id: M1
    kind: ratio
    a: lea-p/strong/default
    b: none/no-advice/default
    bound: 1.0
    text: with a strong advisor, the student learns faster than TD3 alone
  - id: M2
    kind: ratio
    a: lea-p/strong/default
    b: none/no-advice/default
    bound: 2.0
    text: at least twice TD3's return, the goal's factor, this early
  - id: M3
    kind: ratio
    a: lea-p/random-only/default
    b: none/no-advice/default
    bound: 0.9
    text: with only a useless advisor, at least 0.9x TD3
