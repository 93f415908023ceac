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
