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

Hardware (the env's ``conditions="hardware"``: force noise and offset, Coulomb friction, encoder
counts, filtered-difference velocities, the DC motors, no pre-load): :class:`SurfacePIDLocal`
documents what the implementation adds next to the equation each addition serves, and switches
it on from the nominal conditions of its context (:class:`SurfaceBaseline`).
"""

from __future__ import annotations

import math

import numpy as np

from ..models.constraints import surface_regressor, tool_angle, wrap_angle
from ..models.local_surface import LocalSurfaceEstimator
from ..models.small import floats_n, solve3, tangent_part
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
        """Keep (copies of) the last contact point, normal and tool angle."""
        self.point = np.array(point, float)
        self.normal = np.array(normal, float)
        self.phi = phi

    def torque(self, q, dq):
        target = FreeMotionLaw.retreat_target(self.point, self.normal, self.depth)
        return self.law.torque(q, dq, np.array([target[0], target[1], self.phi]))


def _within(t: float, limit: float) -> bool:
    """|t| <= limit (a NaN is not)."""
    return abs(t) <= limit


def safe_ik(model, x, fallback):
    """IK of (x, y, phi), or ``fallback`` (the last q_d) when the pose is out of reach."""
    try:
        return model.ik(x)
    except ValueError:
        return np.asarray(fallback, float)


def local_desired(progress, ref, point, normal, arc_radius):
    """Desired (x, y, phi) and (x', y', 0) on the local line through ``point`` with ``normal``
    (5.1), tool along -n (5.2), as tuples of floats (``ref`` = (p_d, p_d', ...); ``point``,
    ``normal`` 2-vectors)."""
    (p_x, p_y), (n_x, n_y) = floats_n(point, 2), floats_n(normal, 2)
    r, dr = floats_n(ref, len(ref))[:2]
    phi_d = tool_angle((n_x, n_y))  # (5.2)
    if progress == "x":
        slope = -n_x / n_y  # the local line (5.1): n^T (x - x(t - tau)) = 0
        return (r, p_y + slope * (r - p_x), phi_d), (dr, slope * dr, 0.0)
    # along the tangent (-n_y, n_x) (increasing theta) by arc_radius per rad of normal-angle error
    t_x, t_y = -n_y * arc_radius, n_x * arc_radius
    err = wrap_angle(r - math.atan2(n_y, n_x))
    return (p_x + t_x * err, p_y + t_y * err, phi_d), (t_x * dr, t_y * dr, 0.0)


def prior_normal(ctx) -> np.ndarray:
    """The unit normal at the known start point of the context's initial estimate,
    W_x^T(x0) theta^_S(0) (3.14)-(3.16): the direction to press along before the first contact."""
    W = surface_regressor(ctx.surface_kind, ctx.start_point, ctx.known_offset)
    n = W.T @ np.asarray(ctx.initial_estimate, float)
    return n / np.linalg.norm(n)


def rated_force_noise(conditions) -> float:
    """sqrt(sigma^2 + sigma_b^2) (N per axis) of the force sensor's rated noise and offset in the
    nominal conditions (0 where the context has none)."""
    if conditions is None:
        return 0.0
    return math.hypot(conditions.force_noise, conditions.force_bias)


class SurfaceBaseline(Policy):
    """A surface-tracking baseline whose gains a hardware implementation changes.

    ``hardware_gains(context)`` returns the gains that the nominal conditions of the context
    (:attr:`ControllerContext.conditions <contactgym.envs.schema.ControllerContext>`: the
    sensor's rated noise, the nominal friction, whether the motors are there) call for; at every
    ``reset`` they replace the defaults, except gains given explicitly (``make_baseline(env,
    name, **gains)`` or ``set_gains``), which always win. With the ideal conditions it returns
    nothing: the law runs with its default gains, as it always did. Drawn per-episode values are
    never seen (the context has none).
    """

    def __init__(self, env, **gains):
        self._explicit = set()
        super().__init__(env, **gains)

    def set_gains(self, **gains) -> None:
        super().set_gains(**gains)
        self._explicit.update(gains)

    def hardware_gains(self, ctx) -> dict:
        """What both surface laws add for a noisy sensor: the contact threshold ``min_force``
        at 4.5 sqrt(sigma^2 + sigma_b^2), so that noise alone never reads as contact."""
        sigma = rated_force_noise(ctx.conditions)
        if sigma > 0:
            return {"min_force": max(self.default_gains["min_force"], 4.5 * sigma)}
        return {}

    def _tune(self, ctx) -> None:
        """Take the gains for the context's nominal conditions and what every law reads from the
        context: the arm model, the control period and the torque limits."""
        tuned = self.hardware_gains(ctx) if ctx.conditions is not None else {}
        for name, default in self.default_gains.items():
            if name not in self._explicit:
                value = tuned.get(name, default)
                self.gains[name] = np.array(value, float) if np.ndim(value) else float(value)
        self.model, self.dt, self.limit = ctx.model, ctx.dt, ctx.torque_limit
        self._limit = np.asarray(self.limit, float).tolist()  # the floats the step compares


class SurfacePIDLocal(SurfaceBaseline):
    """(3.6)-(3.9) with (3.2)/(3.5) local estimation.

    Gains (the thesis gives none), tuned on plane60 at T = 4 ms for the rigid simulated arm:
    k_v = 40 sits below the explicit-discretisation limit k_v T/h_min < 2 (h_min ~ 0.14 kg m^2
    gives ~70; k_v = 80 already loses the contact on plane60); k_p = 1500 and k_i = 1e4 satisfy
    k_p^2 >= 4 k_v k_i (Theorem 3.1) and keep sqrt(k_p/h) T < 0.5; k_F = 10 1/s is the force-
    integral rate (A.24). ``arc_radius`` (m per rad of normal-angle error) is only used for the
    "angle" progress; ``normal_filter`` (s, 0 = the thesis's raw normal) low-passes the measured
    normal: 0.1 s keeps plane60 in contact with Coulomb friction 0.1, but it destabilises the
    "angle" progress loop, hence the default 0. The recovery gains are Cartesian PD gains.

    The projection acts as Q v = v - J_phi^T (J_phi v)/(J_phi J_phi^T) (2.19-2.21, the kernel
    :func:`~contactgym.models.small.tangent_part`, without forming Q) and q_d' = J(q_d)^-1 x_d'
    comes from :func:`~contactgym.models.small.solve3`.

    What a hardware implementation adds (:meth:`hardware_gains`, from the nominal conditions;
    docs/conditions/surface_tracking.md has the table and the evaluation):

    - the motors (``motor_dynamics``): (k_p, k_v, k_i, k_F) = (5000, 150, 20000, 10), the
      prototype set of docs/papers.md TN4. The reflected damping (321, 321, 233 N m s/rad)
      dominates the joints, so k_v may reach 150 (below joint 3's 234, TN4) and
      k_p^2 = 2.5e7 >= 4 k_v k_i = 1.2e7 (Theorem 3.1); the stiffer k_p holds the position
      against the motors' damping (k_p = 1500 with the other three as here ends plane60 with a
      9.5 N force error on the hardware profile);
    - a noisy or offset sensor (``force_noise``, ``force_bias``) or friction (``friction``): the
      normal of (3.5) through a 0.1 s low-pass (``normal_filter``), and the tool angle of (5.2)
      through a further 3 s one (``orientation_filter``, started bumplessly at the tool's angle):
      sliding friction tilts the measured force by atan(mu) = 5.7 deg and the tilt flips with
      the sliding direction; joint 3, against its 234 N m s/rad of motor damping, turns at most
      40/234 = 0.17 rad/s at its torque limit, so a tool angle that follows the flips saturates
      it and the force with it (without this filter plane60 ends with a 25 N force error);
    - the contact threshold ``min_force`` (N) at 4.5 sqrt(sigma^2 + sigma_b^2) of the rated
      noise (3.2 N at the hardware profile), so that noise alone never reads as contact;

    and, in every profile: before the first contact (an unloaded start, ``preload=False``, where
    the thesis's E1 found its start point by contact detection) the arm holds gravity and
    presses lambda_d along the prior normal of the context's initial estimate (the feedforward
    -J_phi^T lambda_d of (3.6)); and anti-windup: the integrals of (3.6) and (3.9) stop while a
    joint torque is at its limit (conditional integration), so neither winds up while the arm
    cannot follow.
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
        "orientation_filter": 0.0,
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
        "orientation_filter": (0.0, 10.0),
    }

    def hardware_gains(self, ctx) -> dict:
        """The hardware additions the nominal conditions call for (class docstring)."""
        conditions, out = ctx.conditions, super().hardware_gains(ctx)
        if conditions.motor_dynamics:
            out.update(kp=5000.0, kv=150.0, ki=20000.0, kF=10.0)  # docs/papers.md TN4
        if rated_force_noise(conditions) > 0 or conditions.friction > 0:
            out.update(normal_filter=0.1, orientation_filter=3.0)
        return out

    def _reset(self, ctx):
        self._tune(ctx)
        g = self.gains
        self.progress = ctx.progress
        self.prior_normal = prior_normal(ctx)
        tau_f = g["normal_filter"]  # low-pass time constant (s) of the measured normal
        smoothing = tau_f / (tau_f + self.dt) if tau_f > 0 else 0.0
        self.estimator = LocalSurfaceEstimator(ctx.delay_steps, g["min_force"], smoothing)
        self.estimator.reset(ctx.start_point)
        kp_c = np.array([g["recovery_kp"], g["recovery_kp"], 0.05 * g["recovery_kp"]])
        kv_c = np.array([g["recovery_kv"], g["recovery_kv"], 0.05 * g["recovery_kv"]])
        self.recovery = ContactRecovery(self.model, kp_c, kv_c)
        self.int_q = None  # int dq~, pre-loaded at the first contact sample
        self.dF = 0.0
        self.recovering = False
        self.q_d = None
        self.n_phi = None  # the orientation filter's normal

    def _preload(self, q, J_phi):
        """Integrators that make the first torque g(q) - J_phi^T lambda_d (docs/papers.md TN3):
        k_i int dq~ = -g(q) and k_F dF = J_phi g / (J_phi J_phi^T)."""
        grav = self.model.gravity(q)
        ki, kF = self.gains["ki"], self.gains["kF"]
        self.int_q = -grav / ki if np.all(np.asarray(ki) > 0) else np.zeros(3)
        self.dF = J_phi.dot(grav) / J_phi.dot(J_phi) / kF if kF > 0 else 0.0

    def _tool_normal(self, normal, phi):
        """The normal the tool angle phi_d of (5.2) follows: the measured one, or (hardware) its
        low-pass with time constant ``orientation_filter``, started at the tool's angle phi."""
        tau_o = self.gains["orientation_filter"]
        if tau_o <= 0:
            return normal
        if self.n_phi is None:  # bumpless: the tool's current direction, -(cos phi, sin phi)
            self.n_phi = -np.array([math.cos(phi), math.sin(phi)])
        n = self.n_phi + self.dt / (tau_o + self.dt) * (normal - self.n_phi)
        self.n_phi = n / math.sqrt(n.dot(n))
        return self.n_phi

    def act(self, obs):
        g, m, est = self.gains, self.model, self.estimator
        q, dq, x = obs["q"], obs["dq"], obs["pose"]  # pose = fk(q) = (x, y, phi)
        normal, contact = est.update(x[:2], obs["force"])  # (3.5), low-passed on hardware
        lam_d = float(obs["force_ref"][0])
        if normal is None or not contact:
            if normal is None:  # never touched: gravity, and lambda_d along the prior normal
                J_prior = self.prior_normal @ m.jacobian(q)[:2]
                return torque_to_action(m.gravity(q) - J_prior * lam_d, self.limit)
            self.recovering = True
            return torque_to_action(self.recovery.torque(q, dq), self.limit)
        lam = est.force_magnitude  # ||f_e||
        J_phi = normal @ m.jacobian(q)[:2]  # (3.5)
        if self.int_q is None or self.recovering:
            self._preload(q, J_phi)
            self.recovering = False
        xd, vd = local_desired(
            self.progress, obs["progress_ref"], est.delayed_point, normal, g["arc_radius"]
        )
        if g["orientation_filter"] > 0:  # (5.2) on the slow normal (hardware)
            xd = (xd[0], xd[1], tool_angle(self._tool_normal(normal, x[2])))
        q_d = self.q_d = safe_ik(m, xd, q if self.q_d is None else self.q_d)
        dq_d = solve3(m.jacobian(q_d), vd)  # q_d' = J(q_d)^-1 x_d'
        e, de = q - q_d, dq - dq_d  # dq~ (3.7) and its rate
        v = g["kp"] * e + g["kv"] * de + g["ki"] * self.int_q
        tau = (-tangent_part(J_phi, v) - J_phi * (lam_d - g["kF"] * self.dF)).tolist()  # (3.6)
        limit = self._limit
        if all(map(_within, tau, limit)):  # anti-windup: integrate while unsaturated
            self.int_q = self.int_q + self.dt * e
            self.dF += self.dt * (lam - lam_d)  # (3.8)-(3.9)
        self.recovery.remember(x[:2], normal, xd[2])
        return torque_to_action(tau, limit)


def make_pid_local(env, **gains):
    return SurfacePIDLocal(env, **gains)
