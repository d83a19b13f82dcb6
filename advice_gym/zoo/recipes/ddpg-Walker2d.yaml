# Weak, medium and strong advisors for Walker2d-v5 (the paper's Fig. 5): DDPG on the target
# itself, its actor after 1, 50 and 200 episodes.
target: Walker2d-v5
ships:
  ddpg-Walker2d-weak: student_episode1
  ddpg-Walker2d-medium: student_episode50
  ddpg-Walker2d-strong: student_episode200
train:
  env_id: Walker2d-v5
  total_steps: 200000
  seed: 0
  agent: {algorithm: ddpg}
  advice: {method: none}
  snapshot_episodes: [1, 50, 200]
  max_episodes: 200
  eval_every: 5000
  eval_episodes: 5
