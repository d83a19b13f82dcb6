# TD3 on the source task Walker2dBackward (paid for moving backward: the adversary of the bad-advice experiment), an advisor for Walker2d-v5.
target: Walker2d-v5
ships:
  td3-Walker2dBackward: student_best
train:
  env_id: advice_gym/Walker2dBackward-v0
  total_steps: 150000
  seed: 0
  agent: {algorithm: td3, warmup_steps: 5000}
  advice: {method: none}
  eval_every: 5000
  eval_episodes: 5
