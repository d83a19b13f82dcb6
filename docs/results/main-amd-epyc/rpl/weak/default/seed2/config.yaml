preset: authors
env_id: Hopper-v5
env_kwargs: {}
total_steps: 150000
seed: 2
agent:
  algorithm: ddpg
  hidden_sizes:
  - 256
  - 256
  gamma: 0.99
  tau: 0.005
  batch_size: 256
  buffer_size: 1000000
  warmup_steps: 1000
  actor_lr: 0.001
  critic_lr: 0.001
  exploration_noise: 0.2
  epsilon: 0.2
  train_freq: 10000
  gradient_steps: 1000
  optimizer: rmsprop
  max_grad_norm: 0.5
  n_critics: 1
  target_critics: null
  critic_layer_norm: false
  actor_q: first
  policy_delay: 1
  target_policy_noise: 0.0
  target_noise_clip: 0.5
  acting: torch
advice:
  method: rpl
  advisors:
  - format: zoo
    path: ddpg-Hopper-weak
    name: null
    options: {}
  random_advisor: false
  commitment: 5
  reuse_prob: 0.2
  selection_critic: target
  beta_a: 1.0
  finetune_from: null
  options: {}
eval_every: 10000
eval_episodes: 5
checkpoint_every: 10000
max_episodes: null
snapshot_episodes: []
snapshot_steps: []
out_dir: runs/main/rpl/weak/default/seed2
threads: 1
device: cpu
progress: false
tensorboard: true
