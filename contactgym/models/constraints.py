"""Contact surfaces as constraints phi(x) = 0 in unit-gradient form (numpy only).

The free side is phi > 0 and ||grad phi|| = 1 on the surface, so the force the surface exerts on
the tip is f_e = lambda * grad phi (thesis 3.11). ``x`` is the position of the tip centre: the
simulation layer builds the physical body offset by the tip radius, so one definition serves the
controller's geometry and the simulator's body (:mod:`contactgym.sim.surfaces`).

Parametrisations J_phi_x^T = W_x^T(x) theta_S (thesis 3.14):
- plane (3.18-3.22): theta_S = n (unit normal), W_x = I;
- circle (5.12-5.14, with the [CORR] W_x^T = [[x, -1], [y, 0]] of docs/papers.md T10):
  theta_S = (1/R, h/R), centre at y = k known (the thesis has k = 0); ``theta``/``regressor``
  take the general centre via the known k;
- sphere (3.23-3.29): theta_S = (1/R, h/R, i/R, k/R), W_x = [[x, y, z], -I].
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np


def _as_vec(v, n, name):
    a = np.asarray(v, dtype=float).reshape(-1)
    if a.shape != (n,) or not np.all(np.isfinite(a)):
        raise ValueError(f"{name} must be {n} finite numbers, got {v!r}")
    return a


@dataclass(frozen=True)
class Plane:
    """phi(x) = n^T (x - x0), n a unit normal pointing to the free side; 2-D or 3-D."""

    point: np.ndarray
    normal: np.ndarray

    @classmethod
    def from_angle(cls, point, angle_deg: float) -> Plane:
        """A line in the x-y plane through ``point`` at ``angle_deg`` from the x axis, normal
        (-sin a, cos a) (thesis 5.4), i.e. the free side is above the line."""
        a = np.deg2rad(float(angle_deg))
        return cls(_as_vec(point, 2, "point"), np.array([-np.sin(a), np.cos(a)]))

    def __post_init__(self):
        p = np.asarray(self.point, float)
        n = np.asarray(self.normal, float)
        if p.shape != n.shape or p.ndim != 1 or p.size not in (2, 3):
            raise ValueError("plane point and normal must both be 2- or 3-vectors")
        norm = np.linalg.norm(n)
        if not np.isfinite(norm) or norm < 1e-12:
            raise ValueError("plane normal must be a finite non-zero vector")
        object.__setattr__(self, "point", p)
        object.__setattr__(self, "normal", n / norm)

    kind = "plane"

    def phi(self, x):
        return float(self.normal @ (np.asarray(x, float)[: self.normal.size] - self.point))

    def grad(self, x):
        return self.normal.copy()

    @property
    def theta(self):
        return self.normal.copy()

    def regressor(self, x):
        """W_x(x) = I."""
        return np.eye(self.normal.size)

    def gradient_from_theta(self, theta, x):
        return np.asarray(theta, float)

    def project(self, x):
        """Closest point on the surface."""
        x = np.asarray(x, float)[: self.normal.size]
        return x - self.phi(x) * self.normal


@dataclass(frozen=True)
class Circle:
    """phi(x) = (||x - c||^2)/(2R) - R/2 in the x-y plane (thesis 5.12); free side outside."""

    center: np.ndarray
    radius: float

    kind = "circle"

    def __post_init__(self):
        c = _as_vec(self.center, 2, "center")
        if not np.isfinite(self.radius) or self.radius <= 0:
            raise ValueError(f"radius must be positive, got {self.radius!r}")
        object.__setattr__(self, "center", c)
        object.__setattr__(self, "radius", float(self.radius))

    def phi(self, x):
        d = np.asarray(x, float)[:2] - self.center
        return float(d @ d / (2 * self.radius) - self.radius / 2)

    def grad(self, x):
        return (np.asarray(x, float)[:2] - self.center) / self.radius

    @property
    def theta(self):
        """theta_S = (1/R, h/R) (5.13); the centre height k is the known offset."""
        return np.array([1.0 / self.radius, self.center[0] / self.radius])

    def regressor(self, x):
        """W_x = [[x, y - k], [-1, 0]], so W_x^T theta = (x - h, y - k)/R (docs/papers.md T10)."""
        x = np.asarray(x, float)
        return np.array([[x[0], x[1] - self.center[1]], [-1.0, 0.0]])

    def gradient_from_theta(self, theta, x):
        return self.regressor(x).T @ np.asarray(theta, float)

    @classmethod
    def from_theta(cls, theta, k: float = 0.0) -> Circle:
        return cls(np.array([theta[1] / theta[0], k]), 1.0 / theta[0])

    def point_at(self, angle_deg: float):
        a = np.deg2rad(angle_deg)
        return self.center + self.radius * np.array([np.cos(a), np.sin(a)])

    def project(self, x):
        d = np.asarray(x, float)[:2] - self.center
        return self.center + self.radius * d / math.sqrt(d @ d)  # = np.linalg.norm(d)


@dataclass(frozen=True)
class Sphere:
    """phi(x) = ||x - c||^2/(2R) - R/2 (thesis 3.23); free side outside."""

    center: np.ndarray
    radius: float

    kind = "sphere"

    def __post_init__(self):
        c = _as_vec(self.center, 3, "center")
        if not np.isfinite(self.radius) or self.radius <= 0:
            raise ValueError(f"radius must be positive, got {self.radius!r}")
        object.__setattr__(self, "center", c)
        object.__setattr__(self, "radius", float(self.radius))

    def phi(self, x):
        d = np.asarray(x, float)[:3] - self.center
        return float(d @ d / (2 * self.radius) - self.radius / 2)

    def grad(self, x):
        return (np.asarray(x, float)[:3] - self.center) / self.radius

    @property
    def theta(self):
        """theta_S = (1/R, h/R, i/R, k/R) (3.25)."""
        return np.concatenate([[1.0], self.center]) / self.radius

    def regressor(self, x):
        """W_x = [[x, y, z], [-1, 0, 0], [0, -1, 0], [0, 0, -1]] (3.27), (4, 3)."""
        return np.vstack([np.asarray(x, float)[:3], -np.eye(3)])

    def gradient_from_theta(self, theta, x):
        return self.regressor(x).T @ np.asarray(theta, float)

    @classmethod
    def from_theta(cls, theta) -> Sphere:
        theta = np.asarray(theta, float)
        return cls(theta[1:] / theta[0], 1.0 / theta[0])

    def project(self, x):
        d = np.asarray(x, float)[:3] - self.center
        return self.center + self.radius * d / math.sqrt(d @ d)  # = np.linalg.norm(d)


def surface_from_dict(d: dict):
    """Build a surface from ``{"kind": "plane", "point": [..], "angle_deg": a}`` (2-D),
    ``{"kind": "plane", "point": [..], "normal": [..]}``, ``{"kind": "circle", "center": [h, k],
    "radius": R}`` or ``{"kind": "sphere", "center": [h, i, k], "radius": R}``. Extra keys are
    left to the caller; malformed input raises ``ValueError``."""
    if not isinstance(d, dict) or "kind" not in d:
        raise ValueError(f"a surface must be a dict with a 'kind', got {d!r}")
    kind = d["kind"]
    try:
        if kind == "plane":
            if "angle_deg" in d:
                return Plane.from_angle(d["point"], float(d["angle_deg"]))
            return Plane(np.asarray(d["point"], float), np.asarray(d["normal"], float))
        if kind == "circle":
            return Circle(np.asarray(d["center"], float), float(d["radius"]))
        if kind == "sphere":
            return Sphere(np.asarray(d["center"], float), float(d["radius"]))
    except KeyError as e:
        raise ValueError(f"surface {kind!r} is missing the key {e.args[0]!r}") from None
    except (TypeError, ValueError) as e:
        raise ValueError(f"malformed {kind!r} surface {d!r}: {e}") from None
    raise ValueError(f"unknown surface kind {kind!r}; expected 'plane', 'circle' or 'sphere'")
