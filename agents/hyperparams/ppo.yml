# PPO hyper-parameters keyed by env id (rl-baselines3-zoo style). Parsed into
# softgrasp_gym.agents.hyperparams.PPOHyperparams: an unknown key is an error, nothing is evaluated.
softgrasp/SlipHold-v0:
  policy: MultiInputPolicy
  n_envs: 4
  n_timesteps: 50000       # the leaderboard budget (scripts/train_leaderboard.sh)
  imu_window: 5            # the policy sees the last 5 IMU samples (IMUWindow wrapper)
  learning_rate: 0.0003
  n_steps: 256             # per env: 1024 steps per update
  batch_size: 256
  n_epochs: 5
  gamma: 0.99
  gae_lambda: 0.95
  clip_range: 0.2
  ent_coef: 0.0
  vf_coef: 0.5
  max_grad_norm: 0.5
  net_arch: [64, 64]
  activation: tanh
  log_std_init: -1.0       # start near the nominal grip, not flailing over [-1, 1]
softgrasp/SlipHold-v2: &sliphold-v2
  policy: MultiInputPolicy
  n_envs: 4
  n_timesteps: 50000       # the v2 leaderboard budget (scripts/sliphold_v2_leaderboard.sh ppo), 5 seeds
  imu_window: 5            # the policy sees the last 5 IMU samples (IMUWindow wrapper)
  learning_rate: 0.0003
  n_steps: 512             # per env: 2048 steps per update (about 4 episodes of 490 steps per env)
  batch_size: 256
  n_epochs: 10
  gamma: 0.99
  gae_lambda: 0.95
  clip_range: 0.2
  ent_coef: 0.0
  vf_coef: 0.5
  max_grad_norm: 0.5
  net_arch: [64, 64]
  activation: tanh
  log_std_init: -1.0       # start near the nominal grip, not flailing over [-1, 1]
softgrasp/SlipHold-v3: *sliphold-v2   # the same task on physics v2: the same settings
softgrasp/SlipHold-v4: *sliphold-v2   # SlipHold-v3 with milder disturbances: the same settings
