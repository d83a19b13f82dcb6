# A sub-optimal expert for dm_control finger-turn_hard (the paper's Fig. 3, whose expert scores
# about 430): DDPG on the task itself for 300,000 steps, its best actor by 20-episode
# evaluations. The task is all or nothing per episode (about 990 or 0), so evaluations over
# few episodes swing widely: a 100,000-step run's 5-episode evaluations went from 0 to 397
# while 10 measured episodes of its actor scored 0.2.
target: dm_control/finger-turn_hard-v0
ships:
  ddpg-finger-turn_hard-expert: student_best
train:
  env_id: dm_control/finger-turn_hard-v0
  total_steps: 300000
  seed: 0
  agent: {algorithm: ddpg}
  advice: {method: none}
  eval_every: 20000
  eval_episodes: 20
  checkpoint_every: 10000
