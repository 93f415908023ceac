# SAC hyper-parameters keyed by env id (rl-baselines3-zoo style). Parsed into
# softgrasp_gym.agents.hyperparams.SACHyperparams: an unknown key is an error, nothing is evaluated.
softgrasp/SlipHold-v0:
  policy: MultiInputPolicy
  n_envs: 1
  n_timesteps: 60000
  imu_window: 5
  learning_rate: 0.0003
  buffer_size: 100000
  learning_starts: 1000
  batch_size: 256
  tau: 0.005
  gamma: 0.99
  train_freq: 1
  gradient_steps: 1
  ent_coef: auto
  net_arch: [256, 256]
  activation: relu
softgrasp/SlipHold-v2: &sliphold-v2
  policy: MultiInputPolicy
  n_envs: 1
  n_timesteps: 100000      # the tuned PPO groups' budget (scripts/sliphold_v2_leaderboard.sh sac)
  imu_window: 5            # the policy sees the last 5 IMU samples (IMUWindow wrapper), as PPO's
  learning_rate: 0.0003
  buffer_size: 100000      # the whole run: nothing is forgotten
  learning_starts: 1000
  batch_size: 256
  tau: 0.005
  gamma: 0.99
  train_freq: 1
  gradient_steps: 1
  ent_coef: auto
  net_arch: [64, 64]       # PPO's width; an SB3 SAC gradient step at 256x256 took 10 ms on this 2-core machine, 4.2 ms at 64x64
  activation: relu
  reward_weights: {effort: 0.0}   # the PPO sweep's finding: the effort term outweighs holding (docs/leaderboard/sweep)
softgrasp/SlipHold-v3: *sliphold-v2   # the same task on physics v2: the same settings
softgrasp/SlipHold-v4: *sliphold-v2   # SlipHold-v3 with milder disturbances: the same settings
