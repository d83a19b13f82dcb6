# Weak, medium and strong advisors for Hopper-v5 (the paper's Fig. 5): DDPG on the target
# itself, its actor after 5,000, 50,000 and 200,000 steps. The paper counts 1, 50 and 200
# episodes; on Hopper-v5 early episodes end within a few dozen steps, so 200 episodes are
# under 30,000 steps and even that snapshot is weak: steps keep the paper's intent.
target: Hopper-v5
ships:
  ddpg-Hopper-weak: student_step5000
  ddpg-Hopper-medium: student_step50000
  ddpg-Hopper-strong: student_step200000
train:
  env_id: Hopper-v5
  total_steps: 200000
  seed: 0
  agent: {algorithm: ddpg}
  advice: {method: none}
  snapshot_steps: [5000, 50000, 200000]
  eval_every: 5000
  eval_episodes: 5
