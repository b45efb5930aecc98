"""The filters a hardware implementation puts between its sensors and its law, shared by the
envs' sensing and the baselines: a first-order low-pass and the filtered backward difference
that turns sampled positions into velocities (on floats, lists of floats or float64 arrays)."""

from __future__ import annotations

import math

import numpy as np

__all__ = ["FilteredDifference", "LowPass"]


class FilteredDifference:
    """Velocities from sampled positions, as a controller without a tachometer derives them: the
    backward difference through a first-order low-pass filter,

        v_k = v_{k-1} + a ((p_k - p_{k-1}) / T - v_{k-1}),   a = 1 - exp(-2 pi f_c T),

    with T the sampling period and f_c the cut-off frequency (the exact discretisation of the
    filter). Given its time constant ``time_constant`` = tau instead, a = T / (T + tau), the
    backward-Euler discretisation of the same filter (tau = 0: the plain backward difference).
    ``reset(p0)`` starts at rest (v_0 = 0, or ``v0``); :meth:`update` takes one sample (floats,
    or a float64 array: the same operations, the same rounding) and returns the new estimate.
    """

    def __init__(
        self, period: float, cutoff_hz: float | None = None, *, time_constant: float | None = None
    ):
        if (cutoff_hz is None) == (time_constant is None):
            raise ValueError("give exactly one of cutoff_hz and time_constant")
        if cutoff_hz is not None and not (period > 0 and cutoff_hz > 0):
            raise ValueError(f"period and cutoff_hz must be > 0, got {period}, {cutoff_hz}")
        if time_constant is not None and not (period > 0 and time_constant >= 0):
            raise ValueError(
                f"period must be > 0 and time_constant >= 0, got {period}, {time_constant}"
            )
        self.period = float(period)
        self.tune(cutoff_hz, time_constant=time_constant)
        self.position = None
        self.velocity = None

    def tune(self, cutoff_hz: float | None = None, *, time_constant: float | None = None):
        """Set the filter's cut-off (or time constant), also while it runs: the state stays."""
        if cutoff_hz is not None:
            self.alpha = float(1.0 - math.exp(-2.0 * math.pi * cutoff_hz * self.period))
        else:
            self.alpha = self.period / (self.period + float(time_constant))

    def reset(self, p0, v0=None):
        """Start at the sample ``p0``, at rest unless ``v0`` is given. A float64 array keeps the
        filter on arrays; anything else (a list, a tuple) on lists of floats."""
        if isinstance(p0, np.ndarray):
            self.position = np.array(p0, float)
            self.velocity = np.zeros_like(self.position) if v0 is None else np.array(v0, float)
        else:
            self.position = list(p0)
            self.velocity = [0.0] * len(self.position) if v0 is None else list(v0)
        return self.velocity

    def update(self, p):
        a, T, p0, v = self.alpha, self.period, self.position, self.velocity
        if isinstance(p0, np.ndarray):  # the same expression, element-wise
            self.velocity = v + a * ((p - p0) / T - v)
            self.position = np.array(p, float)
        else:
            self.velocity = [
                vi + a * ((pi - qi) / T - vi) for pi, qi, vi in zip(p, p0, v, strict=True)
            ]
            self.position = list(p)
        return self.velocity


class LowPass:
    """First-order low-pass of a signal sampled every ``period`` s,

        y_k = y_{k-1} + a (u_k - y_{k-1}),   a = 1 - exp(-2 pi f_c T),

    the discretisation of :class:`FilteredDifference`'s filter, on the signal itself: what a
    hardware implementation puts in front of a noisy sensor. A float or a list of floats in and
    out; it starts at its first sample unless :meth:`reset` sets the state. On white noise of std
    sigma its output has std sigma * :attr:`noise_gain`, sqrt(a / (2 - a))."""

    def __init__(self, period: float, cutoff_hz: float):
        if not (period > 0 and cutoff_hz > 0):
            raise ValueError(f"period and cutoff_hz must be > 0, got {period}, {cutoff_hz}")
        self.period = float(period)
        self.tune(cutoff_hz)
        self.y = None

    def tune(self, cutoff_hz: float) -> None:
        """Set the cut-off frequency, also while the filter runs: the state stays."""
        self.alpha = float(1.0 - math.exp(-2.0 * math.pi * cutoff_hz * self.period))

    @property
    def noise_gain(self) -> float:
        return math.sqrt(self.alpha / (2.0 - self.alpha))

    def reset(self, y0=None):
        self.y = y0 if y0 is None or isinstance(y0, float) else list(y0)
        return self.y

    def update(self, u):
        a, y = self.alpha, self.y
        if y is None:
            self.y = u if isinstance(u, float) else list(u)
        elif isinstance(y, float):
            self.y = y + a * (u - y)
        else:
            self.y = [yi + a * (ui - yi) for yi, ui in zip(y, u, strict=True)]
        return self.y
