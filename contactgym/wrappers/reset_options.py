"""FixedResetOptions: pass the same reset options on every reset (for vectorised training,
where the vector env resets its workers without options)."""

from __future__ import annotations

import gymnasium as gym


class FixedResetOptions(gym.Wrapper, gym.utils.RecordConstructorArgs):
    """Merge ``options`` into the options of every ``reset`` (explicit ones take precedence)."""

    def __init__(self, env, options: dict):
        if not isinstance(options, dict):
            raise ValueError(f"options must be a dict, got {type(options).__name__}")
        gym.utils.RecordConstructorArgs.__init__(self, options=options)
        gym.Wrapper.__init__(self, env)
        self.options = dict(options)

    def reset(self, *, seed=None, options=None):
        merged = {**self.options, **(options or {})}
        return self.env.reset(seed=seed, options=merged or None)
