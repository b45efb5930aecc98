# rl-zoo3 format: one entry per env id. Keys other than the zoo's own (policy, n_timesteps,
# n_envs, env_wrapper, ...) are PPO keyword arguments. `default` serves env ids not listed.
default:
  policy: MultiInputPolicy
  n_timesteps: 50000
  n_envs: 1
  n_steps: 1024
  batch_size: 64
  learning_rate: 0.0003
  gamma: 0.99
  policy_kwargs: "dict(net_arch=[64, 64])"
