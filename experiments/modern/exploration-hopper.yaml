# Is it the advice, or the random actions? In `advisor-quality-hopper.yaml` LEA-V with the random
# advisor alone ends at 2.23x TD3 on Hopper-v5 (IQM 744.5 against 333.2, 5 seeds): the uniform
# actions its critic picks won eq. 5 on 10-26% of the training steps, where TD3 takes uniform
# actions only in its first 1,000 steps. This spec asks whether TD3 given as many random actions
# without a critic choosing them, or a longer random warm-up, does as well. Same regime as the
# spec above (TD3, Adam 3e-4, one update per step, noise 0.1, 100,000 steps, 5 seeds).
#
# Conditions: TD3 as there ("default"); TD3 with a uniform random action at each step with
# probability 0.2 ("epsilon-0.2", the rate of the authors' regime, near the share of steps the
# random advisor acted); TD3 with 10,000 uniform random steps before learning ("warmup-10k",
# the warm-up of RL Baselines3 Zoo's TD3 for Hopper); and LEA-V with the random advisor alone
# and with the strong advisor, as there. The "default" conditions are those of
# `advisor-quality-hopper.yaml` with the same configuration: their committed runs are copied
# into this folder (the sweep checks each copied run's configuration against this spec) rather
# than trained again.
#
# Score: a run's mean of its last 3 evaluations (10 deterministic episodes of the student alone
# each). Budget: 2 new conditions x 5 seeds = 10 TD3 runs of 100,000 steps, about 4 CPU-hours
# with 5 seeds stacked in one process on the 2-core AMD EPYC.
name: modern-exploration-hopper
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
  epsilon-0.2: {agent.epsilon: 0.2}
  warmup-10k: {agent.warmup_steps: 10000}
exclude: ["lea-v/*/epsilon-0.2", "lea-v/*/warmup-10k"]
seeds: [0, 1, 2, 3, 4]
last_evaluations: 3
threshold: 500
claims:
  # the random advisor's gain is more than random actions or a longer warm-up give TD3
  - {id: X1, kind: ratio, a: lea-v/random-only/default, b: none/no-advice/epsilon-0.2, bound: 1.0}
  - {id: X1, kind: ratio, a: lea-v/random-only/default, b: none/no-advice/warmup-10k, bound: 1.0}
  # the strong advisor still pays against those two
  - {id: X2, kind: ratio, a: lea-v/strong/default, b: none/no-advice/epsilon-0.2, bound: 1.0}
  - {id: X2, kind: ratio, a: lea-v/strong/default, b: none/no-advice/warmup-10k, bound: 1.0}
  - {id: X3, kind: sooner, a: lea-v/strong/default, b: none/no-advice/epsilon-0.2}
  - {id: X3, kind: sooner, a: lea-v/strong/default, b: none/no-advice/warmup-10k}
  # and the controls themselves: does TD3 gain from either
  - {id: X4, kind: ratio, a: none/no-advice/epsilon-0.2, b: none/no-advice/default, bound: 1.0}
  - {id: X4, kind: ratio, a: none/no-advice/warmup-10k, b: none/no-advice/default, bound: 1.0}
