"""Episode metrics shared by every env (numpy only). Inputs are 1-D arrays over time."""

from __future__ import annotations

import numpy as np


def rms(x) -> float:
    x = np.asarray(x, float)
    return float(np.sqrt(np.mean(x**2))) if x.size else float("nan")


def max_abs(x) -> float:
    x = np.asarray(x, float)
    return float(np.max(np.abs(x))) if x.size else float("nan")


def tail(x, fraction: float = 0.2):
    """The last ``fraction`` of a series (at least one sample)."""
    x = np.asarray(x)
    k = max(1, int(round(len(x) * fraction)))
    return x[-k:]


def overshoot_pct(actual, desired) -> float:
    """max(actual - desired)/desired in %, over the series (docs/papers.md T25), clipped at 0."""
    actual, desired = np.asarray(actual, float), np.asarray(desired, float)
    ok = np.abs(desired) > 1e-9
    if not np.any(ok):
        return 0.0
    return float(max(0.0, np.max((actual[ok] - desired[ok]) / np.abs(desired[ok])) * 100.0))


def settling_time(t, x, target, band: float) -> float:
    """First time after which |x - target| stays within ``band`` (inf if it never settles)."""
    t, x = np.asarray(t, float), np.asarray(x, float)
    target = np.broadcast_to(np.asarray(target, float), x.shape)
    outside = np.abs(x - target) > band
    if not outside.any():
        return float(t[0])
    last = np.nonzero(outside)[0][-1]
    return float(t[last + 1]) if last + 1 < len(t) else float("inf")


def contact_losses(in_contact) -> int:
    """Number of transitions from contact to no contact."""
    c = np.asarray(in_contact, bool)
    return int(np.count_nonzero(c[:-1] & ~c[1:])) if c.size > 1 else 0


def peak(x) -> float:
    return max_abs(x)


def l2_index(errors, dt: float) -> float:
    """Paper 002 eq. 44: sqrt(1/(t - t0) * integral ||x_err||^2), errors (N, m) or (N,)."""
    e = np.asarray(errors, float)
    if e.ndim == 1:
        e = e[:, None]
    if len(e) == 0:
        return float("nan")
    duration = len(e) * dt
    return float(np.sqrt(np.sum(e**2) * dt / duration))


def convergence_time(t, err, tolerance: float) -> float:
    """Time after which ``err`` stays below ``tolerance`` (inf if never)."""
    return settling_time(t, err, 0.0, tolerance)
