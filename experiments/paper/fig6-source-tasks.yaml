# Fig. 6 of the LEA paper, as the paper ran it (2,000,000 steps, 5 seeds, the authors'
# training regime): 1, 2 and 3 advisors trained on modified Walker2d source tasks (the shipped
# zoo), on Walker2d-v5.
# The cpu/ spec of the same name is this one scaled down to a 2-core machine.
name: fig6-source-tasks (paper)
base:
  env_id: Walker2d-v5
  advice.options.advisor: td3-Walker2dSmallThigh  # the finetune method's option
  preset: authors
  total_steps: 2000000
  eval_episodes: 10
methods: [lea-v, lea-p, a2t, finetune, none]
libraries:
  one: [{format: zoo, path: td3-Walker2dSmallThigh}]
  two: [{format: zoo, path: td3-Walker2dSmallThigh}, {format: zoo, path: td3-Walker2dBigFoot}]
  three:
    - {format: zoo, path: td3-Walker2dSmallThigh}
    - {format: zoo, path: td3-Walker2dBigFoot}
    - {format: zoo, path: td3-Walker2dGravityOneAndQuarter}
exclude: ["finetune/two/*", "finetune/three/*"]
seeds: [0, 1, 2, 3, 4]
last_evaluations: 10
threshold: 500
