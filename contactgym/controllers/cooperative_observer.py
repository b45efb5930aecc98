"""Decentralised position/force controller-observer for cooperative robots (paper 000), numpy only.

One law per arm, equations (9)-(24) of Arteaga, Gudino-Lau & Maya-Ortiz (2007) with the
reconstructions of spec 000.2 (Q = I - J^+ J [A1], q'_o = q^' - Lambda z [A2, (15)], the first term
of (18) along q^' [A3]):

    (9)   q'_r  = Q (q'_d - Lambda (q^ - q_d)) + J^+ (p'_d - beta dp + xi_bar phi_f + xi dF)
    (18)  q''_r = Q (q''_d - Lambda (q^' - q'_d)) + J^+ (p''_d - beta dp' + xi_bar zeta + xi dlam)
                  + Q'(q, q'_o) (q'_d - Lambda (q^ - q_d)) + J^+'(q, q'_o) (p'_d - beta dp + ...)
    (21)  tau   = H q''_r + C(q, q'_r) q'_r + D q'_r + g - K_R (q'_o - q'_r)
                  - J_phi^T (lam_d + zeta / B - K_F dF)
    (23)  q^'   = v + Lambda z + k_d z,        (24)  v' = q''_r + k_d Lambda z,      z = q - q^
    (11)  dF = int (lam - lam_d)
    (12)-(14)  w' = -A w + dlam,  phi_f = B w,  zeta = -A phi_f + B dlam

Q' and J^+' along the observer velocity q'_o are computed analytically from J_phi' (spec 000.2,
:func:`contactgym.models.projections.projections_dot`); no signal is differentiated numerically.
In free motion (before the grasp and after the release) Q = I and J_phi = 0 (spec 000.2).

``velocity="numdiff"`` is the comparison of the paper's introduction: the same law fed with a
filtered backward difference of q instead of the observer (q^ = q, z = 0, q'_o = q^' = the
filtered difference).

H q''_r + C(q, q'_r) q'_r + D q'_r + g is the model's recursive Newton-Euler inverse dynamics:
the product C(q, v) v is the same for every factorisation of the Coriolis terms, so this equals
(21) with the Christoffel C, at a tenth of the cost of forming H and C.
"""

from __future__ import annotations

import numpy as np

from .base import Policy, torque_to_action

_I3 = np.eye(3)
_ZERO3 = np.zeros(3)  # z of "numdiff" (read only)


class CooperativeArmLaw:
    """The controller-observer of one arm (index i of paper 000 dropped).

    Args:
        arm: :class:`~contactgym.models.arms.AnthropomorphicModel` of the robot.
        sign: +1 for phi = x - b, -1 for phi = b - x (spec A6: compression positive).
        plane: b (m), the constraint plane x = b of the pad point.
        pad_offset: world vector from the tip-link origin to the pad's contact point (3,).
        dt: control period T_s (s).
        gains: dict with Lambda, K_R (3,), k_d, K_F, xi, xi_bar, A, B, beta.
        velocity: "observer" or "numdiff"; filter_tc: low-pass time constant of "numdiff" (s).

    Each model quantity is computed once per step and shared by the controller and the observer
    (J, J' at q along q'_o, J^+, Q and their derivatives, fk); the gain-derived constants are
    formed once in :meth:`set_gains`. The floating-point operations are those of the plain
    transcription of (9)-(24), in the same order, so the torques are bitwise the same.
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
        self._offset_x = float(self.offset[0])
        self.dt = float(dt)
        self.velocity = velocity
        self.filter_tc = float(filter_tc)
        self.set_gains(gains)
        self.q_hat = None

    def set_gains(self, gains):
        """Take new gains (also mid-episode) and form the constants the step uses."""
        self.g = dict(gains)
        g, T = self.g, self.dt
        self._k, self._kd = float(g["Lambda"]), float(g["k_d"])
        self._k_sum = self._k + self._kd  # (23): Lambda + k_d
        self._kd_k = self._kd * self._k  # (24): k_d Lambda
        self._K_R = np.asarray(g["K_R"], float)
        self._K_F, self._xi, self._xi_bar = float(g["K_F"]), float(g["xi"]), float(g["xi_bar"])
        self._A, self._B, self._beta = float(g["A"]), float(g["B"]), float(g["beta"])
        self._eA = np.exp(-self._A * T)  # exact discretisation of the filter (12)
        self._eA_gain = (1.0 - self._eA) / self._A
        self._alpha = T / (T + self.filter_tc)  # "numdiff" low-pass

    def reset(self, q0):
        self.q_hat = np.array(q0, float)  # initial q^ = q(0), v = 0 (spec 000.2)
        self.v = np.zeros(3)
        self.w = 0.0
        self.dF = 0.0
        self.constrained = False
        self.q_prev = np.array(q0, float)
        self.dq_filt = np.zeros(3)
        self.z = np.zeros(3)
        self.dq_o = np.zeros(3)

    def references(self, x_d, dx_d, ddx_d):
        """q_d = IK(x_d), q'_d = J^-1 x'_d, q''_d = J^-1 (x''_d - J' q'_d) (spec 000.2)."""
        q_d = self.arm.ik(x_d - self.offset)
        J = self.arm.jacobian(q_d)
        dq_d = np.linalg.solve(J, dx_d)
        ddq_d = np.linalg.solve(J, ddx_d - self.arm.jacobian_dot(q_d, dq_d) @ dq_d)
        return q_d, dq_d, ddq_d

    def _constraint_terms(self, q, dq_o):
        """J_phi = sign J_x(q) (1 x 3, kept as the row j), J^+ = j^T (j j^T)^-1, Q = I - J^+ j
        (2.19-2.21) and their derivatives along q'_o (spec 000.2): dJ^+ = dj^T S - J^+ X S with
        S = (j j^T)^-1, X = dj j^T + j dj^T; dQ = -(dJ^+ j + J^+ dj)."""
        arm, sign = self.arm, self.sign
        j = sign * arm.jacobian(q)[0]
        dj = sign * arm.jacobian_dot(q, dq_o)[0]
        S = 1.0 / j.dot(j)
        J_plus = j * S
        Q = _I3 - np.multiply.outer(J_plus, j)
        dJ_plus = dj * S - J_plus * (dj.dot(j) + j.dot(dj)) * S
        dQ = -(np.multiply.outer(dJ_plus, j) + np.multiply.outer(J_plus, dj))
        return j, J_plus, Q, dJ_plus, dQ

    def torque(self, q, lam, x_d, dx_d, ddx_d, lam_d, constrained):
        k, T = self._k, self.dt
        if constrained and not self.constrained:
            self.w, self.dF = 0.0, 0.0  # contact onset: w = 0, dF = 0 (spec 000.2)
        self.constrained = constrained
        q_d, dq_d, ddq_d = self.references(x_d, dx_d, ddx_d)
        observer = self.velocity == "observer"
        if observer:
            z = q - self.q_hat  # (6)
            dq_hat = self.v + self._k_sum * z  # (23)
            dq_o = dq_hat - k * z  # (15) [R]
        else:
            self.dq_filt = self.dq_filt + self._alpha * ((q - self.q_prev) / T - self.dq_filt)
            self.q_prev = q.copy()
            self.q_hat = q.copy()
            z = _ZERO3
            dq_hat = dq_o = self.dq_filt
        a_pos = dq_d - k * (self.q_hat - q_d)
        if constrained:
            j, J_plus, Q, dJ_plus, dQ = self._constraint_terms(q, dq_o)
            B = self._B
            dlam = lam - lam_d  # (8)
            phi_f = B * self.w  # (13)
            zeta = -self._A * phi_f + B * dlam  # (14)
            x = float(self.arm.fk(q)[0])
            dp = self.sign * (x + self._offset_x - self.plane)  # (7), p_d = 0
            b_force = -self._beta * dp + self._xi_bar * phi_f + self._xi * self.dF
            dq_r = Q @ a_pos + J_plus * b_force  # (9)
            ddq_r = (
                Q @ (ddq_d - k * (dq_hat - dq_d))
                + J_plus * (self._xi_bar * zeta + self._xi * dlam)  # p'' - beta dp' = 0
                + dQ @ a_pos
                + dJ_plus * b_force
            )  # (18) [R]
            f_term = j * (lam_d + zeta / B - self._K_F * self.dF)  # J_phi^T (...)
            tau = (
                self.arm.inverse_dynamics(q, dq_r, ddq_r) - self._K_R * (dq_o - dq_r) - f_term
            )  # (21)
            eA = self._eA  # the filter (12) and the force integral (11)
            self.w = eA * self.w + self._eA_gain * dlam
            self.dF = self.dF + T * dlam
        else:  # free motion: Q = I, J_phi = 0
            dq_r = a_pos
            ddq_r = ddq_d - k * (dq_hat - dq_d)
            tau = self.arm.inverse_dynamics(q, dq_r, ddq_r) - self._K_R * (dq_o - dq_r)  # (21)
        if observer:  # integrate the observer (23)-(24)
            self.q_hat = self.q_hat + T * dq_hat
            self.v = self.v + T * (ddq_r + self._kd_k * z)
        self.z = z
        self.dq_o = dq_o
        return tau


#: The paper's gains (spec 000.3), beta = Lambda (spec A5), used unchanged: they violate Theorem
#: 1's sufficient conditions [34]-[35] (spec 000.5) but meet the sampled-data ones on our arms along
#: the whole grasped path: m_eff (xi_bar B + xi) in [0.33, 0.44] (A465) and [0.17, 0.25] (A255),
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
        q = np.asarray(obs["q"], float)
        lam = np.asarray(obs["force"], float)
        x_ref, dx_ref, ddx_ref = obs["x_ref"], obs["dx_ref"], obs["ddx_ref"]
        f_ref = obs["force_ref"]
        constrained = bool(obs["constrained"][0] > 0.5)
        taus = []
        for i, law in enumerate(self.laws):
            s = slice(3 * i, 3 * i + 3)
            taus.append(
                law.torque(
                    q[s],
                    float(lam[0] if self.shared else lam[i]),
                    x_ref[s],
                    dx_ref[s],
                    ddx_ref[s],
                    float(f_ref[i]),
                    constrained,
                )
            )
        if self._diag is not None:  # write-only diagnostics for the env's log (Fig. 5)
            no_observer = self.velocity != "observer"
            self._diag(
                z=None if no_observer else np.concatenate([law.z for law in self.laws]),
                dq_o=np.concatenate([law.dq_o for law in self.laws]),
            )
        return torque_to_action(np.concatenate(taus), self.limits)


class CooperativeNumdiffPolicy(CooperativeObserverPolicy):
    """The same law with velocities from a filtered backward difference of q (no observer)."""

    default_gains = dict(PAPER_GAINS, velocity_filter_tc=0.02)
    gain_ranges = dict(_RANGES, velocity_filter_tc=(0.0, 1.0))
    velocity = "numdiff"


def make_observer(env, **gains):
    return CooperativeObserverPolicy(env, **gains)


def make_numdiff(env, **gains):
    return CooperativeNumdiffPolicy(env, **gains)
