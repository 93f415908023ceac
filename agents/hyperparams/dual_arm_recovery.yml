# PPO hyper-parameters of the DualArmRecovery learners (softgrasp_gym.agents.multiagent_training
# and `softgrasp train --env softgrasp/DualArmRecovery-v0 --hyperparams` this file), keyed by the
# agent: the helper (the Gymnasium env's id) and the holder of the PettingZoo env. Parsed into
# softgrasp_gym.agents.hyperparams.PPOHyperparams: an unknown key is an error.
softgrasp/DualArmRecovery-v0:
  policy: MultiInputPolicy
  n_envs: 4
  n_timesteps: 100000
  imu_window: 5            # the last 5 samples of the holder's glove (IMUWindow)
  learning_rate: 0.0003
  n_steps: 256             # per env: 1024 steps per update
  batch_size: 256
  n_epochs: 5
  gamma: 0.995             # a catch must start ~2 s (140 steps) before the drop it prevents
  gae_lambda: 0.95
  clip_range: 0.2
  ent_coef: 0.0
  vf_coef: 0.5
  max_grad_norm: 0.5
  net_arch: [64, 64]
  activation: tanh
  log_std_init: -1.0       # start near waiting at home, not flailing over [-1, 1]
dual_arm_recovery_v0:holder:
  policy: MultiInputPolicy
  n_envs: 4
  n_timesteps: 100000
  imu_window: 5
  learning_rate: 0.0003
  n_steps: 256
  batch_size: 256
  n_epochs: 5
  gamma: 0.995
  gae_lambda: 0.95
  clip_range: 0.2
  ent_coef: 0.0
  vf_coef: 0.5
  max_grad_norm: 0.5
  net_arch: [64, 64]
  activation: tanh
  log_std_init: -1.0       # start near the protocol's grip, no tilt
