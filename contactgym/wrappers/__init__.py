"""Action re-parametrisations: controller gains and impedance switching as RL actions."""
