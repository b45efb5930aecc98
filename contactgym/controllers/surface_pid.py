"""The PID-type position/force law of the thesis (3.6)-(3.9) with local surface estimation.

    tau = -Q(q) {k_p dq~ + k_v dq~' + k_i int dq~} - J_phi^T (lambda_d - k_F dF)     (3.6)
    dq~ = q - q_d (3.7),  d lambda = lambda - lambda_d (3.8),  dF = int d lambda (3.9)

J_phi = (f_e^T/||f_e||) J(q) (3.5) comes from the measured force; q_d lies on the local tangent
line through the delayed measured point x(t - tau) (5.1, docs/papers.md T21) and is rebuilt every
sample. Progress references:
- "x" (the thesis's plane runs): x_d from the task, y_d on the local line (docs/papers.md TN2).
- "angle" (circle runs): theta_d is the direction of the outward normal, which the force measures
  (theta_n = atan2(n_y, n_x)), so the desired point is the delayed point moved along the local
  tangent by ``arc_radius`` (theta_d - theta_n) — a local law needing no surface parameters
  (``arc_radius`` is a nominal curvature radius, a gain; the loop closes on the measured normal).
Orientation phi_d = atan2(-n_y, -n_x) (5.2, tool into the surface).

Integrators are pre-loaded at reset (docs/papers.md TN3): k_i int dq~ = -g(q0) and
k_F dF = J_phi g/(J_phi J_phi^T), so the first torque is the static g - J_phi^T lambda_d and no
force spike appears.
A lost contact (||f_e|| below ``min_force``) hands over to :class:`ContactRecovery`.
"""

from __future__ import annotations

import math

import numpy as np

from ..models.local_surface import LocalSurfaceEstimator
from ..models.small import solve3
from .base import Policy, torque_to_action
from .free_motion import FreeMotionLaw


class ContactRecovery:
    """Return to the last contact point along the last normal with paper 002's free-motion law
    (PD or Pascal in Jacobian-transpose form), tool held at the last orientation."""

    def __init__(self, model, kp, kv, law="pd", depth=0.005):
        self.law = FreeMotionLaw(model, kp, kv, law=law)
        self.depth = float(depth)
        self.point = None
        self.normal = None
        self.phi = 0.0

    def remember(self, point, normal, phi):
        """Keep the last contact point, normal and tool angle (copied: tuples of floats are
        kept as given, the per-step path passes those)."""
        self.point = point if isinstance(point, tuple) else tuple(np.asarray(point, float).tolist())
        self.normal = (
            normal if isinstance(normal, tuple) else tuple(np.asarray(normal, float).tolist())
        )
        self.phi = phi

    def torque(self, q, dq):
        target = FreeMotionLaw.retreat_target(self.point, self.normal, self.depth)
        return self.law.torque(q, dq, np.array([target[0], target[1], self.phi]))


def safe_ik(model, x, fallback):
    """IK of (x, y, phi), or ``fallback`` (the last q_d) when the pose is out of reach."""
    try:
        return model.ik(x)
    except ValueError:
        return np.asarray(fallback, float)


def wrap_angle(a: float) -> float:
    """a wrapped to (-pi, pi]: np.angle(np.exp(1j a)) (the same values) on a float."""
    return float(np.arctan2(math.sin(a), math.cos(a)))


def local_desired(progress, ref, point, normal, arc_radius):
    """Desired (x, y, phi) and (x', y', 0) on the local line through ``point`` with ``normal``,
    as tuples of floats (``ref`` = (p_d, p_d', ...); ``point``, ``normal`` 2-sequences)."""
    n0, n1 = float(normal[0]), float(normal[1])
    p0, p1 = float(point[0]), float(point[1])
    r0, r1 = float(ref[0]), float(ref[1])
    phi_d = float(np.arctan2(-n1, -n0))  # (5.2)
    if progress == "x":
        slope = -n0 / n1  # the local line (5.1): n^T (x - x(t - tau)) = 0
        return (r0, p1 + slope * (r0 - p0), phi_d), (r1, slope * r1, 0.0)
    ta0, ta1 = -n1 * arc_radius, n0 * arc_radius  # tangent (-n_y, n_x) (increasing theta)
    err = wrap_angle(r0 - float(np.arctan2(n1, n0)))
    return (p0 + ta0 * err, p1 + ta1 * err, phi_d), (ta0 * r1, ta1 * r1, 0.0)


def _axes(gain) -> tuple:
    """A scalar or per-joint gain as three floats."""
    if isinstance(gain, float):
        return gain, gain, gain
    return tuple(np.broadcast_to(np.asarray(gain, float), (3,)).tolist())


class SurfacePIDLocal(Policy):
    """(3.6)-(3.9) with (3.2)/(3.5) local estimation.

    Gains (the thesis gives none), tuned on plane60 at T = 4 ms for the rigid simulated arm:
    k_v = 40 sits below the explicit-discretisation limit k_v T/h_min < 2 (h_min ~ 0.14 kg m^2
    gives ~70; k_v = 80 already loses the contact on plane60); k_p = 1500 and k_i = 1e4 satisfy
    k_p^2 >= 4 k_v k_i (Theorem 3.1) and keep sqrt(k_p/h) T < 0.5; k_F = 10 1/s is the force-
    integral rate (A.24). ``arc_radius`` (m per rad of normal-angle error) is only used for the
    "angle" progress; ``normal_filter`` (s, 0 = the thesis's raw normal) low-passes the measured
    normal: 0.1 s keeps plane60 in contact with Coulomb friction 0.1, but it destabilises the
    "angle" progress loop, hence the default 0. The recovery gains are Cartesian PD gains.

    The contact path runs on Python floats (3-vectors as tuples): the projection Q = I - J^+ J
    acts as Q v = v - J_phi^T (J_phi v)/(J_phi J_phi^T) and J(q_d)^-1 v_d comes from
    :func:`~contactgym.models.small.solve3`, the same law as the matrix form up to rounding (a
    few ulp).
    """

    default_gains = {
        "kp": 1500.0,
        "kv": 40.0,
        "ki": 10000.0,
        "kF": 10.0,
        "arc_radius": 0.3,
        "recovery_kp": 3000.0,
        "recovery_kv": 150.0,
        "min_force": 0.5,
        "normal_filter": 0.0,
    }
    gain_ranges = {
        "kp": (0.0, 2e4),
        "kv": (0.0, 500.0),
        "ki": (0.0, 1e5),
        "kF": (0.0, 200.0),
        "arc_radius": (0.01, 2.0),
        "recovery_kp": (0.0, 2e4),
        "recovery_kv": (0.0, 2e3),
        "min_force": (1e-6, 20.0),
        "normal_filter": (0.0, 1.0),
    }

    def _reset(self, ctx):
        g = self.gains
        self.model = ctx["model"]
        self.dt = ctx["dt"]
        self.limit = ctx["torque_limit"]
        self._limits = np.asarray(self.limit, float).tolist()
        self.progress = ctx["progress"]
        tau_f = g["normal_filter"]  # low-pass time constant (s) of the measured normal
        smoothing = tau_f / (tau_f + self.dt) if tau_f > 0 else 0.0
        self.estimator = LocalSurfaceEstimator(ctx["delay_steps"], g["min_force"], smoothing)
        self.estimator.reset(ctx["start_point"])
        kp_c = np.array([g["recovery_kp"], g["recovery_kp"], 0.05 * g["recovery_kp"]])
        kv_c = np.array([g["recovery_kv"], g["recovery_kv"], 0.05 * g["recovery_kv"]])
        self.recovery = ContactRecovery(self.model, kp_c, kv_c)
        self.int_q = None  # pre-loaded at the first contact sample, (3,) floats
        self.dF = 0.0
        self.recovering = False
        self.q_d = None

    def _preload(self, q, j):
        """Integrators that make the first torque g(q) - J_phi^T lambda_d (docs/papers.md TN3)."""
        grav = self.model.gravity(q).tolist()
        ki, kF = self.gains["ki"], self.gains["kF"]
        ki0, ki1, ki2 = _axes(ki)
        self.int_q = (
            (-grav[0] / ki0, -grav[1] / ki1, -grav[2] / ki2)
            if np.all(np.asarray(ki) > 0)
            else (0.0, 0.0, 0.0)
        )
        jj = j[0] * j[0] + j[1] * j[1] + j[2] * j[2]
        jg = j[0] * grav[0] + j[1] * grav[1] + j[2] * grav[2]
        self.dF = jg / jj / kF if kF > 0 else 0.0

    def act(self, obs):
        g = self.gains
        q, dq, f = obs["q"], obs["dq"], obs["force"]
        x = obs["pose"]  # = model.fk(q), (x, y, phi)
        est = self.estimator
        normal, contact = est.update(x[:2], f)
        if normal is None or not contact:
            if normal is None:  # never touched: hold with gravity compensation
                return torque_to_action(self.model.gravity(q), self.limit)
            self.recovering = True
            return torque_to_action(self.recovery.torque(q, dq), self.limit)
        lam = est.force_magnitude  # ||f_e||
        lam_d = float(obs["force_ref"][0])
        n0, n1 = normal.tolist()
        ql = q.tolist()  # the model's trig on floats costs less than on numpy scalars
        (J00, J01, J02), (J10, J11, J12), _ = self.model.jacobian(ql).tolist()
        j0, j1, j2 = n0 * J00 + n1 * J10, n0 * J01 + n1 * J11, n0 * J02 + n1 * J12  # (3.5)
        if self.int_q is None or self.recovering:
            self._preload(q, (j0, j1, j2))
            self.recovering = False
        xd, vd = local_desired(
            self.progress, obs["progress_ref"], est.delayed_point, (n0, n1), g["arc_radius"]
        )
        q_d = self.q_d = safe_ik(self.model, xd, q if self.q_d is None else self.q_d)
        qd0, qd1, qd2 = qdl = q_d.tolist()
        dd0, dd1, dd2 = solve3(self.model.jacobian(qdl), vd).tolist()  # q_d' = J(q_d)^-1 x_d'
        q0, q1, q2 = ql
        w0, w1, w2 = dq.tolist()
        e0, e1, e2 = q0 - qd0, q1 - qd1, q2 - qd2  # (3.7)
        de0, de1, de2 = w0 - dd0, w1 - dd1, w2 - dd2
        kp0, kp1, kp2 = _axes(g["kp"])
        kv0, kv1, kv2 = _axes(g["kv"])
        ki0, ki1, ki2 = _axes(g["ki"])
        i0, i1, i2 = self.int_q
        v0 = kp0 * e0 + kv0 * de0 + ki0 * i0
        v1 = kp1 * e1 + kv1 * de1 + ki1 * i1
        v2 = kp2 * e2 + kv2 * de2 + ki2 * i2
        # -Q v - J_phi^T (lambda_d - k_F dF) with Q v = v - J_phi^T (J_phi v) / (J_phi J_phi^T)
        c = (j0 * v0 + j1 * v1 + j2 * v2) / (j0 * j0 + j1 * j1 + j2 * j2) - (
            lam_d - g["kF"] * self.dF
        )
        t0, t1, t2 = j0 * c - v0, j1 * c - v1, j2 * c - v2  # (3.6)
        T = self.dt
        self.int_q = (i0 + T * e0, i1 + T * e1, i2 + T * e2)
        self.dF += T * (lam - lam_d)  # (3.8)-(3.9)
        x0, x1, _ = x.tolist()
        self.recovery.remember((x0, x1), (n0, n1), xd[2])
        l0, l1, l2 = self._limits
        # torque_to_action: tau / limit clipped to [-1, 1], as float32
        return np.array(
            [
                min(max(t0 / l0, -1.0), 1.0),
                min(max(t1 / l1, -1.0), 1.0),
                min(max(t2 / l2, -1.0), 1.0),
            ],
            dtype=np.float32,
        )


def make_pid_local(env, **gains):
    return SurfacePIDLocal(env, **gains)
