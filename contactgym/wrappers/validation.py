"""Input checks shared by the wrappers (their actions are strict: no silent clipping)."""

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
