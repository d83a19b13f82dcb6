# Fig. 6 of the LEA paper at the scale of a 2-core machine: 1, 2 and 3 advisors trained on
# modified Walker2d source tasks (the shipped zoo), on Walker2d-v5.
# Scaled down from experiments/paper/fig6-source-tasks.yaml: 150,000 steps instead of
# 2,000,000 (15 of the authors' update phases), 3 seeds instead of 5, 5 evaluation episodes
# instead of 10, a threshold of 300 instead of 500; fine-tuning starts from the first advisor
# only.
name: fig6-source-tasks (cpu)
base:
  env_id: Walker2d-v5
  advice.options.advisor: td3-Walker2dSmallThigh  # the finetune method's option
  preset: authors
  total_steps: 150000
  eval_episodes: 5
methods: [lea-v, lea-p, a2t, finetune, none]
libraries:
  one: [{format: zoo, path: td3-Walker2dSmallThigh}]
  two: [{format: zoo, path: td3-Walker2dSmallThigh}, {format: zoo, path: td3-Walker2dBigFoot}]
  three:
    - {format: zoo, path: td3-Walker2dSmallThigh}
    - {format: zoo, path: td3-Walker2dBigFoot}
    - {format: zoo, path: td3-Walker2dGravityOneAndQuarter}
exclude: ["finetune/two/*", "finetune/three/*"]
seeds: [0, 1, 2]
last_evaluations: 3
threshold: 300
