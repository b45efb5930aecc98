"""What the wrappers share: input checks (their actions are strict: no silent clipping) and the
held decision."""

from __future__ import annotations

import numpy as np


def unit_box_action(action, shape: tuple, tolerance: float = 1e-6) -> np.ndarray:
    """``action`` as a float64 array of ``shape`` inside [-1, 1] (``tolerance`` allowed, then
    clipped); anything else raises ``ValueError`` naming the problem."""
    try:
        a = np.asarray(action, dtype=np.float64)
    except (TypeError, ValueError):
        raise ValueError(f"action must be numeric, got {action!r}") from None
    if a.shape != tuple(shape):
        raise ValueError(f"action has shape {a.shape}, expected {tuple(shape)}")
    if not np.isfinite(a).all():
        raise ValueError(f"action has non-finite entries: {a.tolist()}")
    if (np.abs(a) > 1.0 + tolerance).any():
        raise ValueError(f"action {a.tolist()} is outside [-1, 1]")
    return np.minimum(np.maximum(a, -1.0), 1.0)


def decision_settings(decision_period, change_penalty) -> tuple[int, float]:
    """``(decision_period, change_penalty)`` checked: a positive integer (the control steps a
    decision is held for) and a finite number >= 0; anything else raises ``ValueError``."""
    if (
        isinstance(decision_period, bool)
        or not isinstance(decision_period, (int, np.integer, float, np.floating))
        or not np.isfinite(decision_period)
        or int(decision_period) != decision_period
        or decision_period < 1
    ):
        raise ValueError(f"decision_period must be a positive integer, got {decision_period!r}")
    if (
        isinstance(change_penalty, bool)
        or not isinstance(change_penalty, (int, np.integer, float, np.floating))
        or not np.isfinite(change_penalty)
        or change_penalty < 0
    ):
        raise ValueError(f"change_penalty must be a finite number >= 0, got {change_penalty!r}")
    return int(decision_period), float(change_penalty)


def add_terms(total: dict, terms: dict) -> None:
    """Add one control step's reward terms into ``total`` (a term missing so far starts at 0)."""
    for k, v in terms.items():
        total[k] = total.get(k, 0.0) + float(v)


def hold(env, act, obs, steps: int):
    """One decision held for up to ``steps`` control steps of ``env``: ``act(obs)`` gives each
    step's env action from the latest observation. Returns (the last observation, the summed
    reward, the summed reward terms, terminated, truncated, the last step's info); it stops
    early where the episode ends."""
    total, terms = 0.0, {}
    for _ in range(steps):
        obs, reward, terminated, truncated, info = env.step(act(obs))
        total += float(reward)
        add_terms(terms, info.get("reward_terms", {}))
        if terminated or truncated:
            break
    return obs, total, terms, terminated, truncated, info
