preset: modern
env_id: Hopper-v5
env_kwargs: {}
total_steps: 100000
seed: 4
agent:
  algorithm: td3
  hidden_sizes:
  - 256
  - 256
  gamma: 0.99
  tau: 0.005
  batch_size: 256
  buffer_size: 1000000
  warmup_steps: 1000
  actor_lr: 0.0003
  critic_lr: 0.0003
  exploration_noise: 0.1
  epsilon: 0.0
  train_freq: 1
  gradient_steps: 1
  optimizer: adam
  max_grad_norm: null
  n_critics: 2
  target_critics: null
  critic_layer_norm: false
  actor_q: first
  policy_delay: 2
  target_policy_noise: 0.2
  target_noise_clip: 0.5
  acting: torch
advice:
  method: jsrl
  advisors:
  - format: zoo
    path: ddpg-Hopper-weak
    name: null
    options: {}
  random_advisor: true
  commitment: 5
  reuse_prob: 0.2
  commitment_schedule: []
  reuse_schedule: []
  gate: null
  options:
    max_horizon: guide-mean
eval_every: 5000
eval_episodes: 10
checkpoint_every: 10000
max_episodes: null
snapshot_episodes: []
snapshot_steps: []
out_dir: /work/main/runs/modern-jsrl-horizon-mean-weak-hopper/jsrl/weak/guide-mean/seed4
threads: 1
device: cpu
progress: false
tensorboard: true
