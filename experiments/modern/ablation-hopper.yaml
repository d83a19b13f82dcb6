# Which ingredient makes advice pay? LEA-V with the zoo's strong Hopper-v5 advisor (return
# 1006 on the target; the random advisor beside it), in today's training regime (TD3, Adam
# 3e-4, one update per step, noise 0.1, no epsilon), 60,000 steps, 3 seeds: a screening run to
# choose, not a verdict (the claims tool needs 5 seeds).
#
# Variants, each against the paper's rule (reuse 0.2, commitment 5, hard selection, TD3's twin
# critics): reuse 1; commitment 1; IBRL's pessimistic critic (5 members with LayerNorm, the
# target the minimum of 2 drawn at random, the actor ascending the minimum); soft selection
# (candidates drawn from softmax(Q / 1)); and the three first together (LEA-V with IBRL's
# acting and critic).
#
# The rule that chooses, stated before the runs: the variant with the highest mean over its 3
# seeds of the score at 60,000 steps (the mean of the last 3 evaluations) is "the best LEA-V
# configuration"; where another is within 5% of it, the one with fewer changes from the paper's
# rule wins. It then runs as the variant "best" in the 5-seed specs beside this one.
#
# Budget: 6 LEA-V conditions and TD3 x 3 seeds = 21 runs of 60,000 steps, about 7 CPU-hours on
# the 2-core AMD EPYC (about 13 CPU-minutes a TD3 run, 1.5-2x that with five critics).
name: modern-ablation-hopper
base:
  env_id: Hopper-v5
  preset: modern
  agent.algorithm: td3
  total_steps: 60000
  eval_every: 5000
  eval_episodes: 10
methods: [none, lea-v]
libraries:
  strong: [{format: zoo, path: ddpg-Hopper-strong}]
variants:
  paper: {}
  reuse-1: {advice.reuse_prob: 1.0}
  C-1: {advice.commitment: 1}
  pessimistic:
    agent.n_critics: 5
    agent.target_critics: 2
    agent.critic_layer_norm: true
    agent.actor_q: min
  soft: {advice.options: {temperature: 1.0}}
  reuse-1+C-1+pessimistic:
    advice.reuse_prob: 1.0
    advice.commitment: 1
    agent.n_critics: 5
    agent.target_critics: 2
    agent.critic_layer_norm: true
    agent.actor_q: min
exclude:
  - "none/*/reuse-1"
  - "none/*/C-1"
  - "none/*/pessimistic"
  - "none/*/soft"
  - "none/*/reuse-1+C-1+pessimistic"
seeds: [0, 1, 2]
last_evaluations: 3
threshold: 500
