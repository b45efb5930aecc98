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

# gain scheduling around pid_local's hardware gains on plane60 under the thesis's E1
# conditions (reset options {"scenario": "plane60", "randomize": true} in baselines.rl_report;
# rl_zoo3, which has no reset options, takes the randomisation as --env-kwargs randomize:True
# and trains on the default scenario, plane80): factors of the tuned gains, each decision held
# 10 control periods (300 decisions per plane60 episode)
contactgym/SurfaceTrackingHardware-v0:
  policy: MultiInputPolicy
  n_timesteps: 60000
  n_envs: 1
  env_wrapper:
    - contactgym.wrappers.GainSchedule:
        baseline: pid_local
        gains: [kp, kv, ki, kF]
        relative: true
        ranges: {kp: [0.5, 2.0], kv: [0.5, 2.0], ki: [0.5, 2.0], kF: [0.25, 4.0]}
        decision_period: 10
  normalize: "dict(norm_obs=True, norm_reward=False)"
  n_steps: 1500
  batch_size: 250
  n_epochs: 5
  learning_rate: 0.0003
  gamma: 0.99
  gae_lambda: 0.95
  ent_coef: 0.0
  policy_kwargs: "dict(net_arch=[64, 64], log_std_init=-1.5)"

# the observer law's force low-pass (its noise target sets the cut-off) and K_F scheduled around
# their hardware values on the circle at a fifth of its time (111 decisions of 90 ms per episode)
contactgym/CooperativeGraspHardware-v0:
  policy: MultiInputPolicy
  n_timesteps: 30000
  n_envs: 1
  env_wrapper:
    - contactgym.wrappers.GainSchedule:
        baseline: observer
        gains: [force_filter_noise, K_F]
        relative: true
        ranges: {force_filter_noise: [0.25, 4.0], K_F: [0.5, 2.0]}
        decision_period: 10
  normalize: "dict(norm_obs=True, norm_reward=False)"
  n_steps: 1110
  batch_size: 222
  n_epochs: 5
  learning_rate: 0.0003
  gamma: 0.99
  gae_lambda: 0.95
  ent_coef: 0.0
  policy_kwargs: "dict(net_arch=[64, 64], log_std_init=-1.5)"
