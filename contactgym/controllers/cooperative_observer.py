"""Decentralised position/force controller-observer for cooperative robots (paper 000), numpy only.

One law per arm, equations (9)-(24) of Arteaga, Gudino-Lau & Maya-Ortiz (2007) as reconstructed
in docs/papers.md AN1 (Q = I - J^+ J, A1; q'_o = q^' - Lambda z in (15), A2; the first term of
(18) along q^', A3):

    (9)   q'_r  = Q (q'_d - Lambda (q^ - q_d)) + J^+ (p'_d - beta dp + xi_bar phi_f + xi dF)
    (18)  q''_r = Q (q''_d - Lambda (q^' - q'_d)) + J^+ (p''_d - beta dp' + xi_bar zeta + xi dlam)
                  + Q'(q, q'_o) (q'_d - Lambda (q^ - q_d)) + J^+'(q, q'_o) (p'_d - beta dp + ...)
    (21)  tau   = H q''_r + C(q, q'_r) q'_r + D q'_r + g - K_R (q'_o - q'_r)
                  - J_phi^T (lam_d + zeta / B - K_F dF)
    (23)  q^'   = v + Lambda z + k_d z,        (24)  v' = q''_r + k_d Lambda z,      z = q - q^
    (11)  dF = int (lam - lam_d)
    (12)-(14)  w' = -A w + dlam,  phi_f = B w,  zeta = -A phi_f + B dlam

Q' and J^+' along the observer velocity q'_o are computed analytically from J_phi'
(docs/papers.md AN2, the rank-1 case of :func:`contactgym.models.projections.projections_dot`,
applied to vectors); no signal is differentiated numerically.
In free motion (before the grasp and after the release) Q = I and J_phi = 0 (docs/papers.md AN3).

``velocity="numdiff"`` is the comparison of the paper's introduction: the same law fed with a
filtered backward difference of q instead of the observer (q^ = q, z = 0, q'_o = q^' = the
filtered difference).

H q''_r + C(q, q'_r) q'_r + D q'_r + g is the model's recursive Newton-Euler inverse dynamics:
the product C(q, v) v is the same for every factorisation of the Coriolis terms, so this equals
(21) with the Christoffel C, at a tenth of the cost of forming H and C.
"""

from __future__ import annotations

import numpy as np

from ..models.small import solve3
from .base import Policy, torque_to_action


class CooperativeArmLaw:
    """The controller-observer of one arm (index i of paper 000 dropped).

    Args:
        arm: :class:`~contactgym.models.arms.AnthropomorphicModel` of the robot.
        sign: +1 for phi = x - b, -1 for phi = b - x (docs/papers.md A6: compression positive).
        plane: b (m), the constraint plane x = b of the pad point.
        pad_offset: world vector from the tip-link origin to the pad's contact point (3,).
        dt: control period T_s (s).
        gains: dict with Lambda, K_R (3,), k_d, K_F, xi, xi_bar, A, B, beta.
        velocity: "observer" or "numdiff"; filter_tc: low-pass time constant of "numdiff" (s).

    The step runs on plain floats (numpy's per-call cost is many times the arithmetic on
    3-vectors): the state q^, v and the filter are float lists, the gain-derived constants are
    formed once in :meth:`set_gains`, and the rank-1 projections are applied as
    Q a = a - J^+ (j . a) without forming Q. Each model quantity is evaluated once per step.
    """

    def __init__(
        self, arm, sign, plane, pad_offset, dt, gains, velocity="observer", filter_tc=0.02
    ):
        if velocity not in ("observer", "numdiff"):
            raise ValueError(f"velocity must be 'observer' or 'numdiff', got {velocity!r}")
        self.arm = arm
        self.sign = float(sign)
        self.plane = float(plane)
        self.offset = np.asarray(pad_offset, float)
        self._offset = self.offset.tolist()
        self.dt = float(dt)
        self.velocity = velocity
        self.filter_tc = float(filter_tc)
        self.set_gains(gains)
        self._q_hat = None
        self._ref_key = self._ref = None  # the last reference and its joint-space image

    def set_gains(self, gains):
        """Take new gains (also mid-episode) and form the constants the step uses."""
        self.g = dict(gains)
        g, T = self.g, self.dt
        self._k, self._kd = float(g["Lambda"]), float(g["k_d"])
        self._k_sum = self._k + self._kd  # (23): Lambda + k_d
        self._kd_k = self._kd * self._k  # (24): k_d Lambda
        self._K_R = np.broadcast_to(np.asarray(g["K_R"], float), (3,)).tolist()
        self._K_F, self._xi, self._xi_bar = float(g["K_F"]), float(g["xi"]), float(g["xi_bar"])
        self._A, self._B, self._beta = float(g["A"]), float(g["B"]), float(g["beta"])
        self._eA = float(np.exp(-self._A * T))  # exact discretisation of the filter (12)
        self._eA_gain = (1.0 - self._eA) / self._A
        self._alpha = T / (T + self.filter_tc)  # "numdiff" low-pass

    def reset(self, q0):
        self._q_hat = [float(v) for v in q0]  # initial q^ = q(0), v = 0 (docs/papers.md AN3)
        self._v = [0.0, 0.0, 0.0]
        self.w = 0.0
        self.dF = 0.0
        self.constrained = False
        self._q_prev = list(self._q_hat)
        self._dq_filt = [0.0, 0.0, 0.0]
        self._z = [0.0, 0.0, 0.0]
        self._dq_o = [0.0, 0.0, 0.0]

    # the observer's signals as (3,) arrays (diagnostics, tests)
    q_hat = property(lambda self: np.array(self._q_hat), doc="Position estimate q^ (23).")
    v = property(lambda self: np.array(self._v), doc="Observer state v (24).")
    z = property(lambda self: np.array(self._z), doc="Observer error z = q - q^ (6).")
    dq_o = property(lambda self: np.array(self._dq_o), doc="Velocity estimate q'_o (15).")

    def references(self, x_d, dx_d, ddx_d):
        """q_d = IK(x_d), q'_d = J^-1 x'_d, q''_d = J^-1 (x''_d - J' q'_d) (docs/papers.md AN1), as
        lists of 3 floats; a pure function of the pad reference, so the last result is reused
        while the reference holds still (the hold and press phases)."""
        key = tuple(np.asarray(v, float).tolist() for v in (x_d, dx_d, ddx_d))
        if key == self._ref_key:
            return self._ref
        arm, o = self.arm, self._offset
        (x1, x2, x3), dx, (r1, r2, r3) = key
        q_d = arm.ik((x1 - o[0], x2 - o[1], x3 - o[2]))
        J = arm.jacobian(q_d)
        dq_d = solve3(J, dx)
        (a, b, c), (d, e, f), (g, h, i) = arm.jacobian_dot(q_d, dq_d).tolist()
        u1, u2, u3 = dq_d.tolist()
        rhs = (r1 - (a * u1 + b * u2 + c * u3), r2 - (d * u1 + e * u2 + f * u3))
        ddq_d = solve3(J, (*rhs, r3 - (g * u1 + h * u2 + i * u3)))
        self._ref_key, self._ref = key, (q_d.tolist(), [u1, u2, u3], ddq_d.tolist())
        return self._ref

    def torque(self, q, lam, x_d, dx_d, ddx_d, lam_d, constrained):
        """Joint torques (3 floats) of (21) for joint positions ``q`` (3 floats) and the normal
        force ``lam``; advances the observer (23)-(24), the filter (12) and the integral (11).
        3-vectors are unrolled into their components (a comprehension costs more than the
        arithmetic here)."""
        k, T = self._k, self.dt
        if constrained and not self.constrained:
            self.w, self.dF = 0.0, 0.0  # contact onset: w = 0, dF = 0 (docs/papers.md AN3)
        self.constrained = constrained
        (qd1, qd2, qd3), (vd1, vd2, vd3), (ad1, ad2, ad3) = self.references(x_d, dx_d, ddx_d)
        q1, q2, q3 = q
        observer = self.velocity == "observer"
        if observer:
            ksum, (h1, h2, h3), (v1, v2, v3) = self._k_sum, self._q_hat, self._v
            z1, z2, z3 = q1 - h1, q2 - h2, q3 - h3  # (6)
            e1, e2, e3 = v1 + ksum * z1, v2 + ksum * z2, v3 + ksum * z3  # q^' (23)
            o1, o2, o3 = e1 - k * z1, e2 - k * z2, e3 - k * z3  # q'_o (15) [R]
        else:  # q^ = q, z = 0, q'_o = q^' = low-passed backward difference
            (p1, p2, p3), (f1, f2, f3), al = self._q_prev, self._dq_filt, self._alpha
            e1 = o1 = f1 + al * ((q1 - p1) / T - f1)
            e2 = o2 = f2 + al * ((q2 - p2) / T - f2)
            e3 = o3 = f3 + al * ((q3 - p3) / T - f3)
            self._dq_filt, self._q_prev = [o1, o2, o3], [q1, q2, q3]
            (h1, h2, h3) = self._q_hat = [q1, q2, q3]
            z1 = z2 = z3 = 0.0
        # motion terms of (9), (18): a = q'_d - Lambda (q^ - q_d), r = q''_d - Lambda (q^' - q'_d)
        a1, a2, a3 = vd1 - k * (h1 - qd1), vd2 - k * (h2 - qd2), vd3 - k * (h3 - qd3)
        r1, r2, r3 = ad1 - k * (e1 - vd1), ad2 - k * (e2 - vd2), ad3 - k * (e3 - vd3)
        if constrained:
            arm, sign, B = self.arm, self.sign, self._B
            # J_phi = sign J_x(q) (the row j), J^+ = j^T (j j^T)^-1, Q = I - J^+ j (2.19-2.21)
            # and their derivatives along q'_o (docs/papers.md AN2): with S = (j j^T)^-1,
            # dJ^+ = dj^T S - J^+ (dj j^T + j dj^T) S, dQ = -(dJ^+ j + J^+ dj)
            j1, j2, j3 = (sign * v for v in arm.jacobian(q)[0].tolist())
            g1, g2, g3 = (sign * v for v in arm.jacobian_dot(q, (o1, o2, o3))[0].tolist())
            S = 1.0 / (j1 * j1 + j2 * j2 + j3 * j3)
            X = 2.0 * (g1 * j1 + g2 * j2 + g3 * j3)
            p1, p2, p3 = j1 * S, j2 * S, j3 * S  # J^+
            n1, n2, n3 = (g1 - p1 * X) * S, (g2 - p2 * X) * S, (g3 - p3 * X) * S  # dJ^+
            dlam = lam - lam_d  # (8)
            phi_f = B * self.w  # (13)
            zeta = -self._A * phi_f + B * dlam  # (14)
            dp = sign * (float(arm.fk(q)[0]) + self._offset[0] - self.plane)  # (7), p_d = 0
            b_force = -self._beta * dp + self._xi_bar * phi_f + self._xi * self.dF
            # (9): Q a + J^+ b = a + J^+ (b - j a)
            c1 = b_force - (j1 * a1 + j2 * a2 + j3 * a3)
            # (18) [R]: Q r + J^+ (xi_bar zeta + xi dlam) + dQ a + dJ^+ b   (p'' - beta dp' = 0)
            #         = r + J^+ (xi_bar zeta + xi dlam - j r - dj a) + dJ^+ (b - j a)
            c2 = (
                self._xi_bar * zeta
                + self._xi * dlam
                - (j1 * r1 + j2 * r2 + j3 * r3)
                - (g1 * a1 + g2 * a2 + g3 * a3)
            )
            dq_r = (a1 + p1 * c1, a2 + p2 * c1, a3 + p3 * c1)
            ddq_r = (r1 + p1 * c2 + n1 * c1, r2 + p2 * c2 + n2 * c1, r3 + p3 * c2 + n3 * c1)
            f_c = lam_d + zeta / B - self._K_F * self.dF  # J_phi^T f_c in (21)
            f_term = (j1 * f_c, j2 * f_c, j3 * f_c)
            eA = self._eA  # the filter (12) and the force integral (11)
            self.w = eA * self.w + self._eA_gain * dlam
            self.dF = self.dF + T * dlam
        else:  # free motion: Q = I, J_phi = 0
            dq_r, ddq_r, f_term = (a1, a2, a3), (r1, r2, r3), (0.0, 0.0, 0.0)
        t1, t2, t3 = self.arm.inverse_dynamics(q, dq_r, ddq_r).tolist()
        (K1, K2, K3), (y1, y2, y3), (u1, u2, u3) = self._K_R, dq_r, ddq_r
        tau = [  # (21)
            t1 - K1 * (o1 - y1) - f_term[0],
            t2 - K2 * (o2 - y2) - f_term[1],
            t3 - K3 * (o3 - y3) - f_term[2],
        ]
        if observer:  # integrate the observer (23)-(24)
            kd_k = self._kd_k
            self._q_hat = [h1 + T * e1, h2 + T * e2, h3 + T * e3]
            self._v = [
                v1 + T * (u1 + kd_k * z1),
                v2 + T * (u2 + kd_k * z2),
                v3 + T * (u3 + kd_k * z3),
            ]
        self._z, self._dq_o = [z1, z2, z3], [o1, o2, o3]
        return tau


#: The paper's gains (paper 000 section 3), beta = Lambda (docs/papers.md A5), used unchanged: they
#: violate Theorem 1's sufficient conditions (34)-(35) (docs/papers.md A12) but meet the
#: sampled-data ones (docs/papers.md AN4) on our arms along the whole grasped path:
#: m_eff (xi_bar B + xi) in [0.33, 0.44] (A465) and [0.17, 0.25] (A255),
#: K_R T_s / lambda_min(H) <= 0.52 (A465) and 0.39 (A255), with the reflected motor inertia lumped
#: into the link inertias (contactgym.models.arms). "numdiff" adds a 20 ms low-pass (not tuned).
PAPER_GAINS = {
    "Lambda_1": 21.0,
    "Lambda_2": 23.0,
    "K_R1": (60.0, 60.0, 60.0),
    "K_R2": (15.0, 13.0, 13.0),
    "k_d": 4.0,
    "K_F": 3.5,
    "xi": 1e-3,
    "xi_bar": 1e-4,
    "A": 100.0,
    "B": 100.0,
    "beta_1": 21.0,
    "beta_2": 23.0,
}

_RANGES = {
    "Lambda_1": (0.1, 200.0),
    "Lambda_2": (0.1, 200.0),
    "K_R1": (0.0, 1000.0),
    "K_R2": (0.0, 1000.0),
    "k_d": (0.0, 100.0),
    "K_F": (0.0, 100.0),
    "xi": (0.0, 1.0),
    "xi_bar": (0.0, 1.0),
    "A": (0.1, 1e4),
    "B": (0.1, 1e4),
    "beta_1": (0.0, 500.0),
    "beta_2": (0.0, 500.0),
}


class CooperativeObserverPolicy(Policy):
    """Paper 000's decentralised controller-observer for both arms (no velocity measurement).

    Reads ``q``, ``force``, ``x_ref``, ``dx_ref``, ``ddx_ref``, ``force_ref`` and ``constrained``
    from the observation. With ``context["shared_sensor"]`` both arms use the A465's force.
    """

    default_gains = dict(PAPER_GAINS)
    gain_ranges = dict(_RANGES)
    velocity = "observer"

    def _arm_gains(self, i):
        g = self.gains
        K_R = np.broadcast_to(np.asarray(g[f"K_R{i}"], float), (3,)).copy()
        return {
            "Lambda": float(g[f"Lambda_{i}"]),
            "K_R": K_R,
            "k_d": float(g["k_d"]),
            "K_F": float(g["K_F"]),
            "xi": float(g["xi"]),
            "xi_bar": float(g["xi_bar"]),
            "A": float(g["A"]),
            "B": float(g["B"]),
            "beta": float(g[f"beta_{i}"]),
        }

    def _reset(self, context):
        self.laws = []
        for i, arm in enumerate(context["arms"]):
            law = CooperativeArmLaw(
                arm["model"],
                arm["sign"],
                arm["plane"],
                arm["pad_offset"],
                context["dt"],
                self._arm_gains(i + 1),
                velocity=self.velocity,
                filter_tc=self._filter_tc(),
            )
            law.reset(arm["q0"])
            self.laws.append(law)
        self.limits = np.concatenate(
            [np.asarray(a["model"].torque_limit, float) for a in context["arms"]]
        )
        self.shared = bool(context.get("shared_sensor", False))
        self._diag = context.get("diagnostics")

    def _filter_tc(self):
        return float(self.gains.get("velocity_filter_tc", 0.02))

    def set_gains(self, **gains) -> None:
        """Also mid-episode (e.g. under the GainSchedule wrapper): the laws take them at once."""
        super().set_gains(**gains)
        for i, law in enumerate(getattr(self, "laws", ())):
            law.filter_tc = self._filter_tc()
            law.set_gains(self._arm_gains(i + 1))

    def act(self, obs):
        q = np.asarray(obs["q"], float).tolist()
        lam = np.asarray(obs["force"], float).tolist()
        x_ref, dx_ref, ddx_ref = obs["x_ref"], obs["dx_ref"], obs["ddx_ref"]
        f_ref = obs["force_ref"]
        constrained = bool(obs["constrained"][0] > 0.5)
        tau = []
        for i, law in enumerate(self.laws):
            s = slice(3 * i, 3 * i + 3)
            tau += law.torque(
                q[s],
                lam[0] if self.shared else lam[i],
                x_ref[s],
                dx_ref[s],
                ddx_ref[s],
                float(f_ref[i]),
                constrained,
            )
        if self._diag is not None:  # write-only diagnostics for the env's log (Fig. 5)
            no_observer = self.velocity != "observer"
            self._diag(
                z=None if no_observer else np.array([v for law in self.laws for v in law._z]),
                dq_o=np.array([v for law in self.laws for v in law._dq_o]),
            )
        return torque_to_action(np.array(tau), self.limits)


class CooperativeNumdiffPolicy(CooperativeObserverPolicy):
    """The same law with velocities from a filtered backward difference of q (no observer)."""

    default_gains = dict(PAPER_GAINS, velocity_filter_tc=0.02)
    gain_ranges = dict(_RANGES, velocity_filter_tc=(0.0, 1.0))
    velocity = "numdiff"


def make_observer(env, **gains):
    return CooperativeObserverPolicy(env, **gains)


def make_numdiff(env, **gains):
    return CooperativeNumdiffPolicy(env, **gains)
