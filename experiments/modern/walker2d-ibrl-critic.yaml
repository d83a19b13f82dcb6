# Is it the advice or the critic? IBRL differs from TD3 in two ways at once: it consults its
# advisors at every step, and its critic is pessimistic (5 members with LayerNorm, the target
# the minimum of 2 drawn at random, the actor ascending the minimum over the members). In
# `walker2d-advice.yaml` no run trains that critic without advice, so W4 for IBRL (the
# adversary beside the random advisor, against TD3) mixes the two. This spec adds TD3 with
# IBRL's critic and no advice ("pessimistic", the critic keys of `ablation-hopper.yaml`'s
# variant of that name) beside the two conditions it is compared with, whose runs are copied
# from docs/results/modern-walker2d-advice (the same configuration: the sweep checks each copied
# run against this spec) rather than trained again.
#
# Walker2d-v5, today's regime: TD3, Adam 3e-4, one update per step, noise 0.1, no epsilon;
# 150,000 steps; 5 seeds.
#
# Score: the mean of a run's last 3 evaluations (10 deterministic episodes of the student
# alone). Budget: 1 new condition x 5 seeds = 5 runs of 150,000 steps, about 1.1 CPU-hours a
# run on the 2-core AMD EPYC (IBRL took 4425-4516 CPU-seconds a run with the same critic and
# its advisors consulted at every step): about 5.5 CPU-hours, one process a seed (stacking
# loses with five critics on that CPU).
name: modern-walker2d-ibrl-critic
base:
  env_id: Walker2d-v5
  preset: modern
  agent.algorithm: td3
  total_steps: 150000
  eval_every: 5000
  eval_episodes: 10
methods: [none, ibrl]
libraries:
  adversary: [{format: zoo, path: td3-Walker2dBackward}]
variants:
  default: {}
  pessimistic:
    agent.n_critics: 5
    agent.target_critics: 2
    agent.critic_layer_norm: true
    agent.actor_q: min
exclude:
  - "ibrl/*/pessimistic"
seeds: [0, 1, 2, 3, 4]
last_evaluations: 3
threshold: 1000
claims:
  # with the critic held fixed, the adversary costs IBRL at most 10%
  - {id: I1, kind: ratio, a: ibrl/adversary/default, b: none/no-advice/pessimistic, bound: 0.9}
  # the pessimistic critic alone ends above TD3's twin critics
  - {id: I2, kind: ratio, a: none/no-advice/pessimistic, b: none/no-advice/default, bound: 1.0}
