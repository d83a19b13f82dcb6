# A sub-optimal expert for dm_control finger-turn_hard (the paper's Fig. 3, whose expert scores
# about 430): DDPG on the task itself for 100 episodes (100,000 steps), its best-evaluated actor
# (its evaluations swing between about 0 and 400 from one to the next).
target: dm_control/finger-turn_hard-v0
ships:
  ddpg-finger-turn_hard-expert: student_best
train:
  env_id: dm_control/finger-turn_hard-v0
  total_steps: 100000
  seed: 0
  agent: {algorithm: ddpg}
  advice: {method: none}
  snapshot_episodes: [100]
  max_episodes: 100
  eval_every: 10000
  eval_episodes: 5
