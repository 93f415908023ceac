# RecurrentPPO (sb3-contrib) hyper-parameters keyed by env id (rl-baselines3-zoo style). Parsed into
# softgrasp_gym.agents.hyperparams.RecurrentPPOHyperparams: an unknown key is an error, nothing is evaluated.
softgrasp/SlipHold-v2: &sliphold-v2
  policy: MultiInputLstmPolicy
  n_envs: 4
  n_timesteps: 100000      # the tuned PPO groups' budget (scripts/sliphold_v2_leaderboard.sh recurrent)
  imu_window: 1            # the latest IMU sample only: the LSTM's state is the memory, not a frame stack
  learning_rate: 0.0003
  n_steps: 512             # per env, as the tuned PPO: 2048 steps per update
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
  log_std_init: -2.5
  reward_weights: {effort: 0.0}   # the tuned PPO's training reward and exploration (docs/leaderboard/sweep)
  use_sde: true
  sde_sample_freq: -1
  lstm_hidden_size: 64
  n_lstm_layers: 1
  shared_lstm: false
  enable_critic_lstm: true
softgrasp/SlipHold-v3: *sliphold-v2   # the same task on physics v2: the same settings
softgrasp/SlipHold-v4: *sliphold-v2   # SlipHold-v3 with milder disturbances: the same settings
