# Which of LEA-P's two terms pays? In `advisor-quality-hopper.yaml` LEA-P with the zoo's strong
# Hopper-v5 advisor ends at IQM 1723.6 [1542.9, 1782.4] against TD3's 333.2 [281.6, 351.9]
# (5 seeds). It differs from TD3 in two places: eq. 5 at acting (with probability 0.2 the
# critic picks among the advice and the student's action, and a winning advisor acts for 5
# steps), and the imitation term of eq. 2 in the actor's loss (beta_A = 1, towards the best of
# the stored advice and mu(s) as the target critic ranks them). This spec takes each away:
# "acting-only" sets beta_A to 0 (TD3's losses, eq. 5 at acting: LEA-V without its target),
# "imitation-only" sets reuse_prob to 0 (the student always acts; the advice enters only the
# actor's loss). The "default" conditions (TD3, LEA-P and LEA-V with the strong advisor) are
# those of `advisor-quality-hopper.yaml` with the same configuration: their committed runs are
# copied into this folder (the sweep checks each copied run's configuration against this spec)
# rather than trained again.
#
# Hopper-v5, today's regime: TD3, Adam 3e-4, one update per step, noise 0.1, no epsilon;
# 100,000 steps; 5 seeds.
#
# Score: a run's mean of its last 3 evaluations (10 deterministic episodes of the student
# alone), at the end. Budget: 2 new conditions x 5 seeds = 10 runs of 100,000 steps; LEA-P
# took 603-606 CPU-seconds a run on the 2-core AMD EPYC of model 2 and 1559-1571 on model 1:
# about 1.7 CPU-hours on the first, 4.4 on the second, one process a seed.
name: modern-lea-p-terms-hopper
base:
  env_id: Hopper-v5
  preset: modern
  agent.algorithm: td3
  total_steps: 100000
  eval_every: 5000
  eval_episodes: 10
methods: [none, lea-v, lea-p]
libraries:
  strong: [{format: zoo, path: ddpg-Hopper-strong}]
variants:
  default: {}
  acting-only: {advice.options: {beta_a: 0.0}}
  imitation-only: {advice.reuse_prob: 0.0}
exclude:
  - "none/*/acting-only"
  - "none/*/imitation-only"
  - "lea-v/*/acting-only"
  - "lea-v/*/imitation-only"
seeds: [0, 1, 2, 3, 4]
last_evaluations: 3
threshold: 500
claims:
  # T1: the imitation term pays beyond eq. 5 at acting
  - {id: T1, kind: ratio, a: lea-p/strong/default, b: lea-p/strong/acting-only, bound: 1.0}
  # T2: eq. 5 at acting pays beyond the imitation term
  - {id: T2, kind: ratio, a: lea-p/strong/default, b: lea-p/strong/imitation-only, bound: 1.0}
  # T3, T4: each term alone pays against TD3
  - {id: T3, kind: ratio, a: lea-p/strong/imitation-only, b: none/no-advice/default, bound: 1.0}
  - {id: T4, kind: ratio, a: lea-p/strong/acting-only, b: none/no-advice/default, bound: 1.0}
  # T5: LEA-V's target (eq. 6) pays beyond eq. 5 at acting alone
  - {id: T5, kind: ratio, a: lea-v/strong/default, b: lea-p/strong/acting-only, bound: 1.0}
