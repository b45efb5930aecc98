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

# impact switching: one decision per 10 us control period, 5000-step episodes (duration 0.05 s)
contactgym/Impact-v0:
  policy: MultiInputPolicy
  n_timesteps: 100000
  n_envs: 1
  env_wrapper: contactgym.wrappers.ImpedanceSwitch
  normalize: "dict(norm_obs=True, norm_reward=False)"
  learning_starts: 5000
  buffer_size: 100000
  batch_size: 128
  learning_rate: 0.0005
  exploration_fraction: 0.2
  exploration_final_eps: 0.01
  target_update_interval: 2000
  train_freq: 8
  gradient_steps: 1
  gamma: 0.99
  policy_kwargs: "dict(net_arch=[64, 64])"

# the same switching task under paper 003's hardware conditions (velocity and acceleration
# noise, force-sensor noise, K_e drawn per episode): each decision held for 10 control periods
# (100 us, 500 decisions per 50 ms episode), a small price per mass switch against chattering
contactgym/ImpactHardware-v0:
  policy: MultiInputPolicy
  n_timesteps: 100000
  n_envs: 1
  env_wrapper:
    - contactgym.wrappers.ImpedanceSwitch:
        decision_period: 10
        change_penalty: 0.02
  normalize: "dict(norm_obs=True, norm_reward=False)"
  learning_starts: 5000
  buffer_size: 100000
  batch_size: 128
  learning_rate: 0.0005
  exploration_fraction: 0.2
  exploration_final_eps: 0.01
  target_update_interval: 2000
  train_freq: 8
  gradient_steps: 1
  gamma: 0.99
  policy_kwargs: "dict(net_arch=[64, 64])"
