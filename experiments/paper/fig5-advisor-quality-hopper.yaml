# Fig. 5 of the LEA paper, as the paper ran it (2,000,000 steps, 5 seeds, the authors'
# training regime): one weak, medium or strong DDPG advisor trained on the target itself (the
# shipped zoo's ddpg-Hopper-*), on Hopper-v5.
# cpu/fig5-advisor-quality.yaml is this one scaled down to a 2-core machine.
# The zoo's weak, medium and strong advisors were trained for 5,000, 50,000 and 200,000
# steps (the paper: 1, 50 and 200 episodes).
name: fig5-advisor-quality-hopper (paper)
base:
  env_id: Hopper-v5
  preset: authors
  total_steps: 2000000
  eval_episodes: 10
methods: [lea-v, lea-p, rpl, none]
libraries:
  weak: [{format: zoo, path: ddpg-Hopper-weak}]
  medium: [{format: zoo, path: ddpg-Hopper-medium}]
  strong: [{format: zoo, path: ddpg-Hopper-strong}]
seeds: [0, 1, 2, 3, 4]
last_evaluations: 10
threshold: 500
