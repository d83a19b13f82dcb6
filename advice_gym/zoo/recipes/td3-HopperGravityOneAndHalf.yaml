# TD3 on the source task HopperGravityOneAndHalf, an advisor for Hopper-v5.
target: Hopper-v5
ships:
  td3-HopperGravityOneAndHalf: student_best
train:
  env_id: advice_gym/HopperGravityOneAndHalf-v0
  total_steps: 100000
  seed: 0
  agent: {algorithm: td3, warmup_steps: 5000}
  advice: {method: none}
  eval_every: 5000
  eval_episodes: 5
