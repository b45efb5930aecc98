"""Exact solution of paper 003's linear 1-DOF impact model (numpy/scipy only).

The plant is a mass on a line hitting a unilateral spring-damper wall (paper 003 (9)-(10),
docs/papers.md AN8):

    m x'' + b x' + k x = u - F_c,     F_c = K_e (x - x_e) + B_e x'   in contact, else 0,

with contact iff x >= x_e and K_e (x - x_e) + B_e x' >= 0 (the wall only pushes). Positive x'
means penetration; the robot feels -F_c. Two uses:

* the ideal impedance closed loop [10] of the paper: m = M_d, b = B_d, k = K_d, u = ff
  (:func:`impedance_response`, the reference the PyBullet env is checked against);
* the sampled-data loop of a controller that holds u over each control period T on the real plant
  (m = robot mass, b = k = 0) (:func:`sampled_response`).

In each contact mode the system is linear with constant input, so a step is the matrix
exponential of the augmented system; mode changes inside a step are located by bisection on the
same exact solution. No numerical integration error: the only approximations are the output
sampling and the event tolerance (1e-12 s).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .. import metrics


@dataclass(frozen=True)
class Wall:
    """The environment [9]: stiffness K_e (N/m), damping B_e (N s/m), position x_e (m)."""

    K_e: float = 1.0e6
    B_e: float = 10.0
    x_e: float = 0.0

    def __post_init__(self):
        for name in ("K_e", "B_e"):
            v = getattr(self, name)
            if not (np.isfinite(v) and v >= 0):
                raise ValueError(f"Wall.{name} must be a finite number >= 0, got {v!r}")
        if not np.isfinite(self.x_e):
            raise ValueError(f"Wall.x_e must be finite, got {self.x_e!r}")

    def in_contact(self, x: float, v: float) -> bool:
        d = x - self.x_e
        return d >= 0.0 and self.K_e * d + self.B_e * v >= 0.0

    def force(self, x: float, v: float) -> float:
        """Normal force F_c >= 0 the wall exerts (the robot feels -F_c along +x)."""
        if not self.in_contact(x, v):
            return 0.0
        return self.K_e * (x - self.x_e) + self.B_e * v


class LinearImpactPlant:
    """m x'' + b x' + k x = u - F_c with the unilateral wall; exact piecewise-linear steps."""

    def __init__(self, mass: float, wall: Wall, damping: float = 0.0, stiffness: float = 0.0):
        if not (np.isfinite(mass) and mass > 0):
            raise ValueError(f"mass must be positive, got {mass!r}")
        self.m = float(mass)
        self.b = float(damping)
        self.k = float(stiffness)
        self.wall = wall
        self._cache: dict = {}

    def _augmented(self, contact: bool) -> np.ndarray:
        """[[A, e2/m, c], [0...]]: state (x, v), inputs u and the constant 1."""
        K, B = (self.wall.K_e, self.wall.B_e) if contact else (0.0, 0.0)
        m = self.m
        M = np.zeros((4, 4))
        M[0, 1] = 1.0
        M[1, 0] = -(self.k + K) / m
        M[1, 1] = -(self.b + B) / m
        M[1, 2] = 1.0 / m
        M[1, 3] = K * self.wall.x_e / m
        return M

    def _flow(self, contact: bool, h: float) -> np.ndarray:
        key = (contact, h)
        E = self._cache.get(key)
        if E is None:
            from scipy.linalg import expm  # imported on first use: it costs ~0.4 s of env creation

            E = tuple(float(v) for v in expm(self._augmented(contact) * h)[:2].ravel())
            if len(self._cache) < 64:
                self._cache[key] = E
        return E

    def _advance(self, z, u, contact, h):
        e = self._flow(contact, h)
        x, v = z[0], z[1]
        return (
            e[0] * x + e[1] * v + e[2] * u + e[3],
            e[4] * x + e[5] * v + e[6] * u + e[7],
        )

    def step(self, z, u: float, h: float, contact: bool | None = None):
        """Exact state after ``h`` under constant input ``u`` (mode changes located inside).

        Returns (z_new, contact_at_end)."""
        z = (float(z[0]), float(z[1]))
        if contact is None:
            contact = self.wall.in_contact(z[0], z[1])
        remaining = h
        for _ in range(8):  # at most a few mode changes per step
            z_end = self._advance(z, u, contact, remaining)
            if self._mode(z_end, contact) == contact:
                return z_end, contact
            lo, hi = 0.0, remaining  # bisection for the first mode change
            while hi - lo > 1e-12:
                mid = 0.5 * (lo + hi)
                if self._mode(self._advance(z, u, contact, mid), contact) == contact:
                    lo = mid
                else:
                    hi = mid
            z = self._advance(z, u, contact, hi)
            contact = not contact
            remaining -= hi
            if remaining <= 1e-15:
                return z, contact
        return self._advance(z, u, contact, remaining), contact

    def _mode(self, z, contact: bool) -> bool:
        """Contact state at z; a contact that is active is left when its force reaches zero."""
        d = z[0] - self.wall.x_e
        f = self.wall.K_e * d + self.wall.B_e * z[1]
        if contact:
            return f > 0.0 or d > 0.0 and f >= 0.0
        return d >= 0.0 and f > 0.0


def impedance_response(
    M_d: float = 10.0,
    B_d: float = 1.0,
    K_d: float = 0.0,
    ff: float = 100.0,
    wall: Wall | None = None,
    v0: float = 0.1,
    duration: float = 0.3,
    h: float = 1e-6,
) -> dict:
    """The ideal closed loop [10] M_d x'' + (B_d + B_e) x' + (K_d + K_e) x = ff + K_e x_e in
    contact, M_d x'' + B_d x' + K_d x = ff in free flight, from x = x_e, x' = v0 at t = 0.

    Returns arrays t, x, v, force (F_c, N), in_contact, sampled every ``h`` seconds."""
    wall = wall or Wall()
    plant = LinearImpactPlant(M_d, wall, damping=B_d, stiffness=K_d)
    return _run_constant(plant, float(ff), v0, duration, h)


def sampled_response(
    controller, mass: float, wall: Wall, v0: float, duration: float, T: float, substeps: int = 1
) -> dict:
    """The real plant m x'' = u - F_c under a controller sampled every T with zero-order hold.

    ``controller(k, z, F_c) -> u`` is called at t = k T with the exact state z = (x, v) and the
    wall force; ``substeps`` > 1 samples the output inside each period (for peak detection)."""
    plant = LinearImpactPlant(mass, wall)
    return _run(plant, controller, v0, duration, T, substeps)


def _run(plant, controller, v0, duration, T, substeps) -> dict:
    n = int(round(duration / T))
    h = T / substeps
    z = (plant.wall.x_e, float(v0))
    contact = plant.wall.in_contact(z[0], z[1])
    N = n * substeps + 1
    t = np.arange(N) * h
    xs, vs, fs, cs = np.empty(N), np.empty(N), np.empty(N), np.zeros(N, bool)
    xs[0], vs[0], fs[0], cs[0] = z[0], z[1], plant.wall.force(*z), contact
    i = 0
    for k in range(n):
        u = float(controller(k, np.array(z), fs[i]))
        for _ in range(substeps):
            z, contact = plant.step(z, u, h, contact)
            i += 1
            xs[i], vs[i], cs[i] = z[0], z[1], contact
            d = z[0] - plant.wall.x_e
            fs[i] = max(0.0, plant.wall.K_e * d + plant.wall.B_e * z[1]) if contact else 0.0
    return {"t": t, "x": xs, "v": vs, "force": fs, "in_contact": cs}


def _run_constant(plant, u: float, v0, duration, h) -> dict:
    """``_run`` for a constant input and one sample per step, with the step inlined: the same
    arithmetic (bitwise) as ``plant.step``, which handles the steps that change contact mode."""
    n = int(round(duration / h))
    wall = plant.wall
    K, B, x_e = wall.K_e, wall.B_e, wall.x_e
    z = (x_e, float(v0))
    contact = wall.in_contact(z[0], z[1])
    flows = {c: plant._flow(c, h) for c in (False, True)}
    mode = plant._mode
    xs, vs, fs, cs = [z[0]], [z[1]], [wall.force(*z)], [contact]
    for _ in range(n):
        e = flows[contact]
        x, v = z
        z = (e[0] * x + e[1] * v + e[2] * u + e[3], e[4] * x + e[5] * v + e[6] * u + e[7])
        if mode(z, contact) != contact:  # a mode change inside the step: locate it
            z, contact = plant.step((x, v), u, h, contact)
        xs.append(z[0])
        vs.append(z[1])
        cs.append(contact)
        fs.append(max(0.0, K * (z[0] - x_e) + B * z[1]) if contact else 0.0)
    t = np.arange(n + 1) * h
    return {
        "t": t,
        "x": np.array(xs),
        "v": np.array(vs),
        "force": np.array(fs),
        "in_contact": np.array(cs, bool),
    }


def first_contact_duration(t, in_contact) -> float:
    """Length (s) of the first contact phase (to the first loss; the series end if none)."""
    c = np.asarray(in_contact, bool)
    idx = np.flatnonzero(c)
    if idx.size == 0:
        return 0.0
    start = idx[0]
    off = np.flatnonzero(~c[start:])
    end = start + off[0] if off.size else len(c) - 1
    return float(t[end] - t[start])


def coefficient_of_restitution(v, in_contact) -> float:
    """-v_out / v_in of the first impact (nan if the robot never leaves the wall)."""
    c = np.asarray(in_contact, bool)
    idx = np.flatnonzero(c)
    if idx.size == 0:
        return float("nan")
    start = idx[0]
    off = np.flatnonzero(~c[start:])
    if off.size == 0:
        return float("nan")
    return float(-v[start + off[0]] / v[max(start - 1, 0)])


def impact_metrics(t, force, in_contact, ff: float, band_pct: float = 5.0) -> dict:
    """The impact metrics from a force history: peak_force_N, overshoot_pct (over ff),
    settling_time_ms (to stay within +-band_pct % of ff; inf if never), contact_losses,
    contact_duration_ms (of the first impact)."""
    force = np.asarray(force, float)
    settle = metrics.settling_time(t, force, ff, band_pct / 100.0 * abs(ff))
    return {
        "peak_force_N": float(np.max(force)),
        "overshoot_pct": metrics.overshoot_pct(force, np.full_like(force, ff)),
        "settling_time_ms": settle * 1e3,
        "contact_losses": metrics.contact_losses(in_contact),
        "contact_duration_ms": first_contact_duration(t, in_contact) * 1e3,
    }
