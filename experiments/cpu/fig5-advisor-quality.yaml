# Fig. 5 of the LEA paper at the scale of a 2-core machine: one weak, medium or strong DDPG
# advisor trained on the target itself (the shipped zoo's ddpg-Hopper-*), on Hopper-v5.
# Scaled down from experiments/paper/fig5-advisor-quality-hopper.yaml: 150,000 steps instead
# of 2,000,000, 3 seeds instead of 5, 5 evaluation episodes instead of 10,
# a threshold of 300 instead of 500.
name: fig5-advisor-quality (cpu)
base:
  env_id: Hopper-v5
  preset: authors
  total_steps: 150000
  eval_episodes: 5
methods: [lea-v, lea-p, rpl, none]
libraries:
  weak: [{format: zoo, path: ddpg-Hopper-weak}]
  medium: [{format: zoo, path: ddpg-Hopper-medium}]
  strong: [{format: zoo, path: ddpg-Hopper-strong}]
seeds: [0, 1, 2]
last_evaluations: 3
threshold: 300
