# Fig. 5's advisors as the paper counts them: DDPG on Hopper-v5 itself, its actor after 1, 50
# and 200 episodes (the ddpg-Hopper recipe counts 5,000, 50,000 and 200,000 steps instead).
# With 1,000 uniform warm-up steps, the first episode ends before any update: that snapshot
# is the untrained actor.
target: Hopper-v5
ships:
  ddpg-Hopper-episode1: student_episode1
  ddpg-Hopper-episode50: student_episode50
  ddpg-Hopper-episode200: student_episode200
train:
  env_id: Hopper-v5
  total_steps: 1000000
  max_episodes: 200
  seed: 0
  agent: {algorithm: ddpg}
  advice: {method: none}
  snapshot_episodes: [1, 50, 200]
  eval_every: 5000
  eval_episodes: 5
