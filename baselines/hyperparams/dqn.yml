# rl-zoo3 format: one entry per env id; other keys are DQN keyword arguments (Discrete actions:
# use with the impedance wrapper).
default:
  policy: MultiInputPolicy
  n_timesteps: 20000
  n_envs: 1
  learning_starts: 1000
  buffer_size: 50000
  batch_size: 64
  learning_rate: 0.0005
  exploration_fraction: 0.3
  exploration_final_eps: 0.02
  target_update_interval: 500
  train_freq: 4
  gamma: 0.99
  policy_kwargs: "dict(net_arch=[64, 64])"
