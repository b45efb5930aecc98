"""The adaptive position/force law of the thesis (3.56)-(3.67) for a surface of known structure
J_phi_x^T = W_x^T(x) theta_S and unknown theta_S (Assumption 3.2), numpy only.

    J^_phi = theta^_S^T W_x(x) J(q)                                           (3.56)
    q_r'  = Q^ (q_d' - k_p dq~) + (xi/k_Fi) J^_phi^+ (d lambda + k_Fi dF)      (3.58)
    s     = q' - q_r'                                                          (3.61)
    tau   = Y(q, q', q_r', q_r'') theta^_R - K_v s - J^_phi^T (lambda_d - k_Fi dF)   (3.64)
    theta^_R' = -Gamma_R Y^T s                                                 (3.65)
    theta^_S' = -Gamma_S W_x J [q' (d lambda + k_Fi dF) - lambda s] - gamma Gamma_S W_x e_f  (3.66)
    Gamma_S'  = beta Gamma_S - Gamma_S W_x W_x^T Gamma_S  while ||Gamma_S|| <= rho     (3.67)

with e_f = W_x^T theta^_S - f_e/||f_e|| (3.17). Desired trajectory on the *estimated* surface:
plane y_d = y0 - (theta^_1/theta^_2)(x_d - x0) (5.8); circle x_d = R^ cos th + h^, y_d = R^ sin th
+ k (5.15-5.16); phi_d = atan2(-g^_y, -g^_x), g^ = W_x^T theta^ (5.9).

Discretisation (a naive one diverges on the circle, docs/papers.md TN6):
- Gamma_S in information form, implicit Euler of d(Gamma^-1)/dt = -beta Gamma^-1 + W W^T:
  Gamma^-1_{k+1} = (Gamma^-1_k + T W W^T)/(1 + beta T), frozen while ||Gamma_S||_2 > rho (3.67).
- The least-squares term -gamma Gamma W e_f is linear in theta^; it is taken implicitly:
  (I + T gamma Gamma W W^T) theta^_{k+1} = theta^_k + T gamma Gamma W n - T Gamma c_k,
  unconditionally stable for any gamma and T (the explicit step needs T gamma ||Gamma W W^T|| < 2).
- The cross terms c = W J [q'(d lambda + k_Fi dF) - lambda s] of (3.66) are explicit and weighted
  by the gain ``cross`` (1 = the thesis's law, default 0, see the class docstring).
- The least-squares step uses the current sample's normal before the torque is computed
  (the estimate used in (3.56)-(3.64) at sample k already includes f_e(k)).
- q_d', q_d'' are the analytic derivatives for the current (frozen) estimate (no numerical
  differentiation of q_d, which jumps with theta^); q_r'' differentiates only the force-free part
  of (3.58) — Q^(q_d'' - k_p dq~') + xi J^^+ d lambda — dropping the measured d lambda' term and the
  derivatives of Q^, J^^+ (docs/papers.md T22).
theta^_R starts at the model's values (the simulated arm is the model); Gamma_R = gamma_R I.

Hardware (the env's ``conditions="hardware"``): :class:`SurfaceAdaptive` documents what the
implementation adds next to the equation each addition serves, switched on from the nominal
conditions of its context (:class:`~contactgym.controllers.surface_pid.SurfaceBaseline`).
"""

from __future__ import annotations

import math

import numpy as np

from ..models.arms import motor_terms
from ..models.constraints import surface_regressor, tool_angle
from ..models.local_surface import sliding_friction_removed
from ..models.projections import rank1_projections
from .base import torque_to_action
from .surface_pid import (
    ContactRecovery,
    SurfaceBaseline,
    prior_normal,
    rated_force_noise,
    safe_ik,
)


def spectral_norm_2x2(M) -> float:
    """||M||_2 of a 2x2 matrix in closed form: sigma_max^2 = (S + sqrt(S^2 - 4 det^2))/2 with
    S the squared Frobenius norm (an SVD costs ~15 us). Relative error ~1e-8 (cancellation when
    the two singular values nearly coincide)."""
    a, b, c, d = M.ravel().tolist()
    S = a * a + b * b + c * c + d * d
    det = a * d - b * c
    return math.sqrt(0.5 * (S + math.sqrt(max(S * S - 4.0 * det * det, 0.0))))


def gain_bounded(Gamma, rho) -> bool:
    """||Gamma||_2 <= rho (3.67); the closed form decides unless it is within 1e-6 of rho,
    where the SVD norm decides (so the decision is always the SVD's)."""
    norm = spectral_norm_2x2(Gamma) if Gamma.shape == (2, 2) else np.linalg.norm(Gamma, 2)
    if abs(norm - rho) <= 1e-6 * rho:
        norm = np.linalg.norm(Gamma, 2)
    return norm <= rho


def estimated_desired(kind, theta, ref, start, k=0.0):
    """Desired (x, y, phi), velocity and acceleration on the estimated surface (5.8)/(5.15-5.16)
    for the current estimate (held fixed), progress reference ref = (p, p', p'')."""
    p, dp, ddp = ref.tolist() if isinstance(ref, np.ndarray) else ref
    if kind == "plane":
        slope = -theta[0] / theta[1]
        x = np.array([p, start[1] + slope * (p - start[0]), tool_angle(theta)])  # (5.8), (5.9)
        v = np.array([dp, slope * dp, 0.0])
        a = np.array([ddp, slope * ddp, 0.0])
        return x, v, a
    R, h = 1.0 / theta[0], theta[1] / theta[0]
    c, s = math.cos(p), math.sin(p)
    x = np.array([R * c + h, R * s + k, p - np.pi])  # phi_d = theta - pi (5.9)
    v = np.array([-R * s * dp, R * c * dp, dp])
    a = np.array([-R * (c * dp**2 + s * ddp), R * (-s * dp**2 + c * ddp), ddp])
    return x, v, a


class SurfaceAdaptive(SurfaceBaseline):
    """(3.56)-(3.67).

    Gains (the thesis gives none), tuned on plane80 and circle at T = 3 ms:
    - k_p = 20 1/s, xi = 0.001, k_Fi = 10 1/s (the prototype values of docs/papers.md TN5);
    - K_v = diag(40, 40, 10): a scalar 40 saturates the 40 N m joint-3 torque on the first
      sample (a 3 deg orientation error times K_v k_p), which lifted the tip off plane80;
    - gamma = 40, Gamma_S(0) = 50 I, beta = 0.2, rho = 100: a large initial gain so that the
      estimate agrees with the first force samples before the arm moves (with the prototype's
      Gamma_S(0) = 0.05 I the initial 20 deg orientation error of the thesis's guess lost the
      contact at t = 0.05 s), then Gamma_S decays to beta (W W^T)^-1 with time constant 1/beta,
      which filters sensor noise (final force error with 0.5 N noise on plane80: 19 / 14 / 4 N
      for beta = 50 / 1 / 0.2);
      rho >= ||Gamma_S(0)|| and >= beta/lambda_min(W W^T) so (3.67) does not freeze it
      (docs/papers.md TN7);
    - gamma_R = 0: the simulated arm is the model, theta^_R starts exact (3.65 is implemented);
    - cross = 0: the explicit cross terms of (3.66) are dropped (cross = 1 leaves a 3.8 mm /
      7.5 N final error on plane80 and 5.8 mm / 11 N on the circle; the least-squares term
      alone gives the convergence);
    - pull_max = 0.2 rad/s bounds ||Q^ k_p dq~|| in (3.58) (active only in large transients,
      such as the thesis's 10 cm initial arc error on the circle; 0.5 lost the contact once).

    What a hardware implementation adds (:meth:`hardware_gains`, from the nominal conditions;
    docs/conditions/surface_tracking.md has the table and the evaluation):

    - a noisy or offset sensor, or friction: the prototype values of the least squares, on a
      plane Gamma_S(0) = 0.05 I and beta = 0.05 (docs/papers.md TN5, with gamma = 40), on the
      circle Gamma_S(0) = 0.5 I, beta = 0.5 and gamma = 4 (TN6), whose W_x W_x^T has a 30 times
      smaller eigenvalue (det = y^2) and needs the larger gain to converge within the run. The
      ideal tuning's Gamma_S(0) = 50 I makes theta^_S follow the first, noisy and
      friction-tilted samples (on the hardware profile it ends plane80 and the circle about
      1.9 mm off);
    - friction (``friction``): e_f of (3.17) from the force with its sliding friction removed,
      and a dead zone. Coulomb friction acts along the sliding velocity v, so f - (f.v) v/|v|^2
      is the normal force alone (:func:`~contactgym.models.local_surface.
      sliding_friction_removed`, with the weight w = |v|^4/(|v|^4 + v_0^4), ``slip_speed``
      v_0 = 5 mm/s); v is the tip velocity J(q) q' through a 5 Hz low-pass in the plane
      (``slip_cutoff_hz``: a velocity of a few encoder counts per sample has no reliable
      direction, and filtering the Cartesian vector keeps a straight path's direction). Near
      rest the friction is stuck and has no known direction: the least-squares term of (3.66)
      then acts only on the part of e_f outside the friction cone, ||e_f|| beyond
      (atan mu + 3 sqrt(sigma^2 + sigma_b^2)/lambda)(1 - w) (a dead zone, the classic robust
      modification of an adaptive law against a bounded disturbance). The plane80 line rises
      5.5 m per m of x, so 0.1 deg of normal error moves its desired point (5.8) by 1 mm along
      the line: without the two, the tip drifts by centimetres;
    - a noisy sensor: the contact threshold ``min_force`` at 4.5 sqrt(sigma^2 + sigma_b^2);
    - the motors (``motor_dynamics``): theta^_R with the motors lumped (the context's model),
      the motor damping's share of Y theta^_R, D_n^-1 D_f q_r', through a 20 ms low-pass
      (``damping_ff_filter``, the arm's mechanical time constant (H_11 + r^2 J_m)/(r^2 K_a
      K_b/R_a) ~ 20 ms): a step of q_r' times the 100-fold damping is a torque step of tens of
      N m whose inertial response lifts the tip off the circle at the first sample; and
      pull_max = 0.1 rad/s, so that the bounded pull times joint 3's motor damping, 23 N m,
      stays within its 40 N m (0.2 rad/s asks 47 N m);

    and, in every profile, before the first contact (an unloaded start, ``preload=False``) the
    arm holds gravity and presses lambda_d along the initial estimate's normal at the start
    point (the feedforward -J^_phi^T lambda_d of (3.64)).
    """

    default_gains = {
        "kp": 20.0,
        "xi": 0.001,
        "kFi": 10.0,
        "Kv": np.array([40.0, 40.0, 10.0]),
        "gamma": 40.0,
        "beta": 0.2,
        "Gamma_S0": 50.0,
        "rho": 100.0,
        "gamma_R": 0.0,
        "cross": 0.0,
        "pull_max": 0.2,
        "recovery_kp": 3000.0,
        "recovery_kv": 150.0,
        "min_force": 0.5,
        "slip_speed": 0.0,
        "slip_cutoff_hz": 5.0,
        "damping_ff_filter": 0.0,
    }
    gain_ranges = {
        "kp": (0.0, 500.0),
        "xi": (0.0, 1.0),
        "kFi": (1e-3, 200.0),
        "Kv": (0.0, 500.0),
        "gamma": (0.5, 1e4),
        "beta": (1e-6, 1e4),
        "Gamma_S0": (1e-6, 1e5),
        "rho": (1e-6, 1e6),
        "gamma_R": (0.0, 10.0),
        "cross": (0.0, 1.0),
        "pull_max": (1e-3, 1e3),
        "recovery_kp": (0.0, 2e4),
        "recovery_kv": (0.0, 2e3),
        "min_force": (1e-6, 20.0),
        "slip_speed": (0.0, 1.0),
        "slip_cutoff_hz": (0.1, 100.0),
        "damping_ff_filter": (0.0, 1.0),
    }

    def hardware_gains(self, ctx) -> dict:
        """The hardware additions the nominal conditions call for (class docstring)."""
        conditions, out = ctx.conditions, super().hardware_gains(ctx)
        if rated_force_noise(conditions) > 0 or conditions.friction > 0:
            if ctx.surface_kind == "plane":
                out.update(Gamma_S0=0.05, beta=0.05)  # docs/papers.md TN5
            else:
                out.update(Gamma_S0=0.5, beta=0.5, gamma=4.0)  # docs/papers.md TN6
        if conditions.friction > 0:
            out["slip_speed"] = 0.005
        if conditions.motor_dynamics:
            out.update(pull_max=0.1, damping_ff_filter=0.02)
        return out

    def _reset(self, ctx):
        self._tune(ctx)
        g = self.gains
        self.kind = ctx.surface_kind
        if self.kind not in ("plane", "circle"):
            raise ValueError(f"adaptive baseline supports plane and circle, got {self.kind!r}")
        self.k = float(ctx.known_offset)
        self.start = np.asarray(ctx.start_point, float)
        self.report = ctx.report_estimate
        self.theta = np.asarray(ctx.initial_estimate, float).copy()
        p = self.theta.size
        self.Gamma_inv = np.eye(p) / g["Gamma_S0"]
        self.theta_R = self.model.parameters(self.model.motors).copy()
        self.dF = 0.0
        kp_c = np.array([g["recovery_kp"], g["recovery_kp"], 0.05 * g["recovery_kp"]])
        kv_c = np.array([g["recovery_kv"], g["recovery_kv"], 0.05 * g["recovery_kv"]])
        self.recovery = ContactRecovery(self.model, kp_c, kv_c)
        self.touched = False
        self.q_d = None
        self.prior_normal = prior_normal(ctx)
        # hardware: the friction cone's half-width (rad) and the rated noise (N) of the dead
        # zone, the low-passed tip velocity of the slip direction, the motor damping
        cond = ctx.conditions
        self.cone = math.atan(cond.friction) if cond is not None else 0.0
        self.sigma = rated_force_noise(cond)
        self.v_slip = None
        self.slip_alpha = 1.0 - math.exp(-2.0 * math.pi * g["slip_cutoff_hz"] * self.dt)
        self.motor_damping = motor_terms()[1] if self.model.motors else None
        self.damping_ff = None

    @property
    def estimate(self) -> np.ndarray:
        return self.theta.copy()

    def _measured_normal(self, f, lam, q, dq, W):
        """The unit normal n = f_e/||f_e|| of (3.5) that the least-squares step of (3.66) pulls
        W_x^T theta^ towards; with friction (``slip_speed`` > 0) from the force without its
        sliding friction, and moved by the dead zone (class docstring)."""
        v0 = self.gains["slip_speed"]
        if v0 <= 0:
            return f / lam
        v = self.model.jacobian(q)[:2] @ dq  # the tip's velocity, low-passed in the plane
        v = self.v_slip = (
            v if self.v_slip is None else self.v_slip + self.slip_alpha * (v - self.v_slip)
        )
        f_n, w = sliding_friction_removed(f, v, v0)
        n = f_n / math.sqrt(f_n.dot(f_n))
        dead = (self.cone + 3.0 * self.sigma / lam) * (1.0 - w)  # at rest: the cone
        e_f = W.T @ self.theta - n  # (3.17)
        e = math.sqrt(e_f.dot(e_f))
        if e <= dead:  # inside the cone: the estimate is held
            return W.T @ self.theta
        return n + (dead / e) * e_f  # the cone's edge

    def act(self, obs):
        g = self.gains
        m, T = self.model, self.dt
        q, dq, f = obs["q"], obs["dq"], obs["force"]
        x = obs["pose"]  # = m.fk(q)
        lam = math.sqrt(f.dot(f))  # ||f_e||
        if self.report is not None:
            self.report(self.theta.copy())
        lam_d = float(obs["force_ref"][0])
        if lam < g["min_force"]:
            if not self.touched:  # before the first contact: gravity, lambda_d along the prior
                J_prior = self.prior_normal @ m.jacobian(q)[:2]
                return torque_to_action(m.gravity(q) - J_prior * lam_d, self.limit)
            return torque_to_action(self.recovery.torque(q, dq), self.limit)
        self.touched = True
        dlam = lam - lam_d  # (3.59)
        W = surface_regressor(self.kind, x, self.k)  # W_x (3.14)
        n = self._measured_normal(f, lam, q, dq, W)  # (3.5)
        # least-squares part of (3.66) with (3.67), implicit, using this sample's normal first
        Gamma = np.linalg.inv(self.Gamma_inv)
        A = np.eye(self.theta.size) + T * g["gamma"] * Gamma @ W @ W.T
        self.theta = np.linalg.solve(A, self.theta + T * g["gamma"] * Gamma @ W @ n)
        if gain_bounded(Gamma, g["rho"]):  # (3.67) bounded gain, information form
            self.Gamma_inv = (self.Gamma_inv + T * W @ W.T) / (1.0 + g["beta"] * T)
        J = m.jacobian(q)
        Jp = J[:2]
        J_phi = (self.theta @ W @ Jp)[None, :]  # (3.56)
        Jpinv, Q = rank1_projections(J_phi[0])
        # desired trajectory on the estimated surface (5.8), (5.15-5.16), (5.9)
        xd, vd, ad = estimated_desired(
            self.kind, self.theta, obs["progress_ref"], self.start, self.k
        )
        q_d = self.q_d = safe_ik(m, xd, q if self.q_d is None else self.q_d)
        Jd = m.jacobian(q_d)
        dq_d = np.linalg.solve(Jd, vd)
        ddq_d = np.linalg.solve(Jd, ad - m.jacobian_dot(q_d, dq_d) @ dq_d)
        e, de = q - q_d, dq - dq_d
        pull = g["kp"] * e
        norm = np.linalg.norm(Q @ pull)
        if norm > g["pull_max"]:  # bounded position correction (large transients only)
            pull = pull * (g["pull_max"] / norm)
        dq_r = Q @ (dq_d - pull) + g["xi"] / g["kFi"] * Jpinv * (dlam + g["kFi"] * self.dF)
        ddq_r = Q @ (ddq_d - g["kp"] * de) + g["xi"] * Jpinv * dlam  # force-free part only
        s = dq - dq_r  # (3.61)
        Y = m.regressor(q, dq, dq_r, ddq_r)
        tau = (
            Y @ self.theta_R - np.asarray(g["Kv"]) * s - J_phi[0] * (lam_d - g["kFi"] * self.dF)
        )  # (3.64)
        if self.motor_damping is not None and g["damping_ff_filter"] > 0:
            # hardware: the motor damping's share D_n^-1 D_f q_r' of Y theta^_R, low-passed
            ff = self.motor_damping * dq_r
            prev = np.zeros(3) if self.damping_ff is None else self.damping_ff
            self.damping_ff = prev + T / (g["damping_ff_filter"] + T) * (ff - prev)
            tau = tau - ff + self.damping_ff
        # ---- updates
        self.recovery.remember(x[:2], n, xd[2])
        self.theta_R = self.theta_R - T * g["gamma_R"] * (Y.T @ s)  # (3.65)
        if g["cross"] != 0.0:  # (3.66) first term (a zero weight leaves theta^ unchanged)
            cross = W @ Jp @ (dq * (dlam + g["kFi"] * self.dF) - lam * s)
            self.theta = self.theta - T * g["cross"] * np.linalg.inv(self.Gamma_inv) @ cross
        self.dF += T * dlam  # (3.60)
        return torque_to_action(tau, self.limit)


def make_adaptive(env, **gains):
    return SurfaceAdaptive(env, **gains)


__all__ = ["SurfaceAdaptive", "estimated_desired", "make_adaptive"]
