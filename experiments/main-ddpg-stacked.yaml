# The DDPG condition of the authors'-regime main job (experiments/main-authors-regime.yaml,
# the same configuration and seeds),
# its 3 seeds trained in one process with their networks stacked, to compare with the same
# seeds trained one per process:
#   advice-gym sweep experiments/main-ddpg-stacked.yaml --out runs/main-ddpg-stacked \
#       --stack-seeds 3 --jobs 1
name: DDPG of the main job, seeds stacked in one process
base:
  env_id: Hopper-v5
  preset: authors
  total_steps: 150000
  eval_episodes: 5
methods: [none]
libraries:
  weak: [{format: zoo, path: ddpg-Hopper-weak}]
seeds: [0, 1, 2]
last_evaluations: 3
threshold: 300
