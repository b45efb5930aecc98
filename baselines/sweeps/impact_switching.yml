# Training sweep: DQN and PPO x 3 seeds (6 trials) on Impact-v0 with ImpedanceSwitch. The agent
# picks M_min or M_max of the impedance loop (each choice held 10 control periods = 100 us) on
# random walls; it is scored on the peak impact force next to law (37) (mass_switching) and the
# fixed impedance, on the same evaluation episodes.
#
#   python -m baselines.sweep baselines/sweeps/impact_switching.yml            # this machine
#   python -m baselines.sweep baselines/sweeps/impact_switching.yml --address HEAD:6379
#
# Sized for a laptop: about a minute per trial, 2 at once, a few minutes in all (10k steps is far
# from the 100k the README's results use; raise trial.timesteps for real numbers).
#
# Impact-v0 is the simulated stand-in: once the hardware env ImpactHardware-v0 exists, it
# replaces it here (trial.env), with the same wrapper and metrics.
metric: peak_force_N
mode: min
max_concurrent: 2
columns:
  - settling_time_ms
  - contact_losses
  - analytic.mass_switching.peak_force_N
  - analytic.fixed.peak_force_N
# Early stopping fed by the evaluations every eval_freq steps (uncomment to use):
# scheduler: {type: asha, grace_period: 5000, reduction_factor: 2}
trial:
  kind: train
  env: contactgym/Impact-v0
  wrapper: impedance
  wrapper_kwargs: {decision_period: 10}
  env_kwargs: {duration: 0.05}
  reset_options: {randomize: true}
  algo: {grid: [dqn, ppo]}
  seed: {grid: [0, 1, 2]}
  timesteps: 10000
  eval_freq: 2500
  eval_episodes: 3
  compare: [fixed, mass_switching]
  hyperparams:  # rl-zoo3 names over baselines/hyperparams/<algo>.yml
    dqn: {learning_starts: 1000, exploration_fraction: 0.3, target_update_interval: 500}
    ppo: {n_steps: 1000, batch_size: 100}
