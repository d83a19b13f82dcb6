# What a bad advisor costs LEA-P. In `advisor-quality-hopper.yaml` LEA-P (eq. 5 acting, TD3's
# own target, the imitation of the best-ranked advice in the actor's loss) is the method whose
# first seeds with the strong Hopper advisor run furthest ahead of TD3; `walker2d-advice.yaml`
# tests the bad-advice half of the goal (0.9x TD3 or better with an adversarial advisor) for
# LEA-V and IBRL only. This spec adds LEA-P with the same library: the zoo's
# td3-Walker2dBackward (trained on a source task that pays for moving backward; -32 on the
# target) beside the random advisor, at LEA-P's defaults ("default": reuse 0.2, commitment 5)
# and with the gate on whole advisors at its default settings ("gate": window 50,
# min_segments 10, z 1.96, probe 0.1). TD3's runs (none/no-advice/default) are copied from
# docs/results/modern-walker2d-advice (the same configuration: the sweep checks each copied
# run against this spec) rather than trained again.
#
# Walker2d-v5, today's regime: TD3, Adam 3e-4, one update per step, noise 0.1, no epsilon;
# 150,000 steps; 5 seeds.
#
# Score: the mean of a run's last 3 evaluations (10 deterministic episodes of the student
# alone). Budget: 2 new conditions x 5 seeds = 10 runs of 150,000 steps. LEA-P trained Hopper-v5
# for 100,000 steps in 1559-1571 CPU-seconds and LEA-V at its defaults Walker2d-v5 for 150,000
# in 2376-2429 on the 2-core AMD EPYC: about 0.7 CPU-hours a run, 7 CPU-hours in all, one
# process a seed; "default" runs first.
name: modern-walker2d-adversary-lea-p
base:
  env_id: Walker2d-v5
  preset: modern
  agent.algorithm: td3
  total_steps: 150000
  eval_every: 5000
  eval_episodes: 10
methods: [none, lea-p]
libraries:
  adversary: [{format: zoo, path: td3-Walker2dBackward}]
variants:
  default: {}
  gate: {advice.gate: {}}
exclude:
  - "none/*/gate"
seeds: [0, 1, 2, 3, 4]
last_evaluations: 3
threshold: 1000
claims:
  # the goal's bad-advice half for LEA-P: the adversary costs it at most 10% of TD3's return
  - {id: P1, kind: ratio, a: lea-p/adversary/default, b: none/no-advice/default, bound: 0.9}
  - {id: P1, kind: ratio, a: lea-p/adversary/gate, b: none/no-advice/default, bound: 0.9}
