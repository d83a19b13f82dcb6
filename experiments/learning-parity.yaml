# advice-gym's side of the learning-parity comparison with Stable-Baselines3, as a sweep: our
# DDPG and TD3 on Hopper-v5 and Walker2d-v5 with the hyperparameters of
# benchmarks/learning_parity.py (SB3's TD3 defaults; DDPG as SB3 defines it: one critic, no
# policy delay, no target smoothing). tests/test_benchmarks.py checks that every run here has
# the configuration the benchmark trains. The benchmark trains both libraries and evaluates
# their saved policies alike; this spec adds what the sweep runner gives: seeds stacked in one
# process, the sweep report, and a resumable grid.
#   advice-gym sweep experiments/learning-parity.yaml --out runs/learning-parity --stack-seeds 5
name: learning parity, advice-gym's DDPG and TD3 (SB3's hyperparameters)
base:
  total_steps: 100000
  eval_every: 10000
  eval_episodes: 10
  agent:
    hidden_sizes: [256, 256]
    actor_lr: 3.0e-4
    critic_lr: 3.0e-4
    batch_size: 256
    buffer_size: 1000000
    tau: 0.005
    gamma: 0.99
    warmup_steps: 1000
    exploration_noise: 0.1
    target_noise_clip: 0.5
methods: [none]
variants:
  ddpg-Hopper-v5: &ddpg
    env_id: Hopper-v5
    agent.algorithm: ddpg
    agent.n_critics: 1
    agent.policy_delay: 1
    agent.target_policy_noise: 0.0
  td3-Hopper-v5: &td3
    env_id: Hopper-v5
    agent.algorithm: td3
    agent.n_critics: 2
    agent.policy_delay: 2
    agent.target_policy_noise: 0.2
  ddpg-Walker2d-v5: {<<: *ddpg, env_id: Walker2d-v5}
  td3-Walker2d-v5: {<<: *td3, env_id: Walker2d-v5}
seeds: [0, 1, 2, 3, 4]
last_evaluations: 3
