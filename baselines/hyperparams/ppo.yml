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

# gain scheduling of pid_local on random surfaces (4000-step episodes at T = 3 ms)
contactgym/SurfaceTracking-v0:
  policy: MultiInputPolicy
  n_timesteps: 90000
  n_envs: 1
  env_wrapper:
    - contactgym.wrappers.GainSchedule:
        baseline: pid_local
  normalize: "dict(norm_obs=True, norm_reward=False)"
  n_steps: 2000
  batch_size: 250
  n_epochs: 5
  learning_rate: 0.0003
  gamma: 0.995
  gae_lambda: 0.95
  ent_coef: 0.0
  policy_kwargs: "dict(net_arch=[64, 64], log_std_init=-1.0)"
