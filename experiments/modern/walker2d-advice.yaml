# Advice from other tasks, and bad advice, in today's training regime on Walker2d-v5: TD3, Adam
# 3e-4, one update per step, noise 0.1, no epsilon; 150,000 steps; 5 seeds.
#
# Libraries, each beside the random advisor: "one" and "three" of the zoo's TD3 advisors of
# modified Walker2d tasks (SmallThigh, then BigFoot and GravityOneAndQuarter; best return on
# the target 1111), cut from one-two-three to one and three to fit the budget; "adversary", the
# zoo's td3-Walker2dBackward, trained on a source task that pays for moving backward (return
# -32 on the target, 3 m backward in 353 steps).
#
# The variant "gate": LEA-V with the gate on whole advisors at its default settings
# (advice.gate: window 50, min_segments 10, z 1.96, probe 0.1), with the adversary only.
# The variant "best": the LEA-V configuration experiments/modern/ablation-hopper.yaml chose by
# the rule stated there, reuse probability 1 (its 3 seeds at 60,000 steps: 772.9, against
# 641.2 for soft selection, the next), on every library; "best-gate": the same with the gate,
# with the adversary only. Both were pre-registered here by name before the ablation finished
# and added when it had, before any run of this spec.
#
# Score: the mean of a run's last 3 evaluations (10 deterministic episodes of the student
# alone). Budget: 12 conditions x 5 seeds = 60 runs of 150,000 steps, about 35 CPU-minutes a
# TD3 run on the 2-core AMD EPYC (more with five critics or with advice at every step): about
# 40 CPU-hours, over several sittings.
name: modern-walker2d-advice
base:
  env_id: Walker2d-v5
  preset: modern
  agent.algorithm: td3
  total_steps: 150000
  eval_every: 5000
  eval_episodes: 10
methods: [none, lea-v, ibrl]
libraries:
  one: [{format: zoo, path: td3-Walker2dSmallThigh}]
  three:
    - {format: zoo, path: td3-Walker2dSmallThigh}
    - {format: zoo, path: td3-Walker2dBigFoot}
    - {format: zoo, path: td3-Walker2dGravityOneAndQuarter}
  adversary: [{format: zoo, path: td3-Walker2dBackward}]
variants:
  default: {}
  gate: {advice.gate: {}}
  best: {advice.reuse_prob: 1.0}
  best-gate: {advice.reuse_prob: 1.0, advice.gate: {}}
exclude:
  - "none/*/gate"
  - "none/*/best"
  - "none/*/best-gate"
  - "ibrl/*/gate"
  - "ibrl/*/best"
  - "ibrl/*/best-gate"
  - "lea-v/one/gate"
  - "lea-v/three/gate"
  - "lea-v/one/best-gate"
  - "lea-v/three/best-gate"
seeds: [0, 1, 2, 3, 4]
last_evaluations: 3
threshold: 1000
claims:
  # advice from source tasks makes TD3 reach 1000 sooner
  - {id: W1, kind: sooner, a: lea-v/one/default, b: none/no-advice/default}
  - {id: W1, kind: sooner, a: lea-v/three/default, b: none/no-advice/default}
  - {id: W1, kind: sooner, a: ibrl/one/default, b: none/no-advice/default}
  - {id: W1, kind: sooner, a: ibrl/three/default, b: none/no-advice/default}
  - {id: W1, kind: sooner, a: lea-v/one/best, b: none/no-advice/default}
  - {id: W1, kind: sooner, a: lea-v/three/best, b: none/no-advice/default}
  # and does not end below 0.9x TD3
  - {id: W2, kind: ratio, a: lea-v/one/default, b: none/no-advice/default, bound: 0.9}
  - {id: W2, kind: ratio, a: lea-v/three/default, b: none/no-advice/default, bound: 0.9}
  - {id: W2, kind: ratio, a: ibrl/one/default, b: none/no-advice/default, bound: 0.9}
  - {id: W2, kind: ratio, a: ibrl/three/default, b: none/no-advice/default, bound: 0.9}
  - {id: W2, kind: ratio, a: lea-v/one/best, b: none/no-advice/default, bound: 0.9}
  - {id: W2, kind: ratio, a: lea-v/three/best, b: none/no-advice/default, bound: 0.9}
  # the student surpasses its best advisor (1111 on the target)
  - {id: W3, kind: above, a: lea-v/three/default, bound: 1111}
  - {id: W3, kind: above, a: ibrl/three/default, bound: 1111}
  - {id: W3, kind: above, a: lea-v/three/best, bound: 1111}
  # a bad advisor costs at most 10%: 0.9x TD3 or better, judged by the interval
  - {id: W4, kind: ratio, a: lea-v/adversary/default, b: none/no-advice/default, bound: 0.9}
  - {id: W4, kind: ratio, a: ibrl/adversary/default, b: none/no-advice/default, bound: 0.9}
  - {id: W4, kind: ratio, a: lea-v/adversary/best, b: none/no-advice/default, bound: 0.9}
  - {id: W4, kind: ratio, a: lea-v/adversary/gate, b: none/no-advice/default, bound: 0.9}
  - {id: W4, kind: ratio, a: lea-v/adversary/best-gate, b: none/no-advice/default, bound: 0.9}
