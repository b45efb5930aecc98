# Robustness grid: every SurfaceTracking-v0 baseline (pid_local, adaptive) under force-sensor
# noise x surface friction, 3 random surfaces each (18 trials of 3 episodes). The baselines are
# tuned for the noise-free, frictionless default; this shows how far they degrade.
#
#   python -m baselines.sweep baselines/sweeps/surface_robustness.yml
#
# force_noise takes the fields of contactgym.sim.ForceNoise (sigma: per-sample Gaussian std in N;
# bias_std: per-episode bias); friction is the surface's Coulomb coefficient (see the
# SurfaceTracking-v0 docstring). scenario "random" is the evaluation case of random planes and
# circles (baselines.evaluate --full); its seeds are replaced by trial.seeds.
metric: force_err_final_N
mode: min
columns:
  - force_err_max_N
  - pos_err_final_mm
  - pos_err_max_mm
  - contact_losses
  - success
trial:
  kind: evaluate
  env: contactgym/SurfaceTracking-v0
  scenario: random
  baseline: {grid: [pid_local, adaptive]}
  env_kwargs:
    force_noise:
      sigma: {grid: [0.0, 0.5, 2.0]}
    friction: {grid: [0.0, 0.1, 0.3]}
  seeds: [0, 1, 2]
