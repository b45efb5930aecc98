"""Scripts: the baseline evaluation (the main job) and stable-baselines3 training."""
