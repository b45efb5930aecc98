# rl-zoo3 format: one entry per env id; other keys are SAC keyword arguments.
default:
  policy: MultiInputPolicy
  n_timesteps: 20000
  n_envs: 1
  learning_starts: 1000
  buffer_size: 100000
  batch_size: 256
  learning_rate: 0.0003
  gamma: 0.99
  policy_kwargs: "dict(net_arch=[64, 64])"
