# SlipHold-v2 PPO sweep (scripts/sliphold_v2_sweep.sh), config effort0-gsde: no effort term, gSDE as effort0.1-gsde.
softgrasp/SlipHold-v2: &sliphold-v2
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
softgrasp/SlipHold-v3: *sliphold-v2   # the same task on physics v2: the v2 winner, not swept on v3
softgrasp/SlipHold-v4: *sliphold-v2   # SlipHold-v3 with milder disturbances: the v2 winner, not swept on v4
