# The SlipHold-v2 sweep's winner (sliphold_v2_effort0-gsde.yml: no effort term in the training reward, gSDE)
# keyed for SlipHold-v0 at v0's leaderboard budget (scripts/train_leaderboard.sh tuned); not swept on v0.
softgrasp/SlipHold-v0:
  policy: MultiInputPolicy
  n_envs: 4
  n_timesteps: 50000
  imu_window: 5
  learning_rate: 0.0003
  n_steps: 512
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
  reward_weights: {effort: 0.0}
  use_sde: true
  sde_sample_freq: -1
