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
filtered difference: :class:`~contactgym.models.filters.FilteredDifference` with the time constant
``velocity_filter_tc``, a = T / (T + tau)).

H q''_r + C(q, q'_r) q'_r + D q'_r + g is the model's recursive Newton-Euler inverse dynamics:
the product C(q, v) v is the same for every factorisation of the Coriolis terms, so this equals
(21) with the Christoffel C, at a tenth of the cost of forming H and C.

What a real sensor adds (the env's hardware conditions), in front of the measured lam of (8) and
switched on from the *nominal* conditions of the controller context (``context.conditions``: the
sensor's rated noise and offset, never an episode's drawn values); with the ideal profile's
conditions both are off and the law is the paper's exactly:

- **tare** (``force_bias`` > 0): the mean reading of each pad sensor in free motion before the
  grasp, while the pad's reference is more than ``TARE_GAP`` from its face, is the sensor's
  offset, subtracted from then on (:class:`SensorTare`). (8) compares lam with lam_d; an offset
  b makes the law hold lam + b = lam_d, and with two sensors whose offsets differ the integral
  (11) of each arm winds up against the other's and the pair drifts along x (hardware profile,
  full schedule, seed 0: 15.8 mm RMS of pad error without the tare, 1.2 mm with it).
- **force low-pass** (``force_noise`` above ``force_filter_noise``): (21) feeds lam through to
  the torque (lam_d + zeta / B = lam - A w), so sensor noise goes one to one into the squeeze.
  A first-order low-pass (:class:`~contactgym.models.filters.LowPass`) with the cut-off of
  :func:`force_cutoff_hz` brings the rated noise down to ``force_filter_noise`` (0.1 N, the
  ideal profile's sensor, which the paper's gains run on unfiltered), but not below
  ``force_cutoff_min_hz`` (1 Hz): below it the lag inside the force loop costs more than the
  noise (:data:`SENSOR_GAINS`). The 0.5 N hardware sensor gets 1.41 Hz.
"""

from __future__ import annotations

import math

import numpy as np

from ..models.filters import FilteredDifference, LowPass
from ..models.small import dot3, solve3
from .base import Policy, torque_to_action


def rank1_pinv(j, dj):
    """J_phi^+ of one constraint row j and its derivative along the motion that gives dj.

    J^+ = j^T (j j^T)^-1 (thesis 2.20, as :func:`contactgym.models.projections.rank1_projections`);
    with the scalar S = (j j^T)^-1,
    dJ^+ = dj^T S - J^+ (dj j^T + j dj^T) S = (dj - 2 (dj j^T) J^+) S (docs/papers.md AN2,
    the rank-1 case of :func:`contactgym.models.projections.pseudo_inverse_dot`). Q = I - J^+ j
    (A1) is applied to vectors as Q u = u - J^+ (j u), never formed.

    On plain floats: j and dj sequences of 3 floats; returns two lists of 3 floats.
    """
    S = 1.0 / dot3(j, j)  # (j j^T)^-1
    J_plus = [j_i * S for j_i in j]
    c = 2.0 * dot3(dj, j)  # 2 dj j^T
    return J_plus, [(dj_i - Jp_i * c) * S for dj_i, Jp_i in zip(dj, J_plus, strict=True)]


#: the tare window ends where a pad's reference comes within this of its face (m): the pads
#: start 4 cm off the faces (docs/papers.md A10), so the window is the first ~5 s of free motion
TARE_GAP = 0.01


class SensorTare:
    """Offsets of force sensors from their readings in free motion (the tare a real F/T sensor
    needs before contact): the running mean of each sensor's readings while its window is open,
    held once the window has closed for good. ``offsets`` is 0 until the first reading."""

    def __init__(self, n: int):
        self.sums, self.counts = [0.0] * n, [0] * n
        self.closed = [False] * n
        self.offsets = [0.0] * n

    def update(self, readings, window) -> list:
        """The readings minus the offsets; ``window[i]``: sensor i is known to touch nothing.
        A window that closes never reopens (the offset of a sensor is taken before contact)."""
        for i, (f, open_) in enumerate(zip(readings, window, strict=True)):
            if self.closed[i]:
                continue
            if open_:
                self.sums[i] += f
                self.counts[i] += 1
                self.offsets[i] = self.sums[i] / self.counts[i]
            elif self.counts[i]:
                self.closed[i] = True
        return [f - b for f, b in zip(readings, self.offsets, strict=True)]


def force_cutoff_hz(sigma: float, target: float, floor_hz: float, period: float) -> float:
    """Cut-off (Hz) of the first-order force low-pass for a sensor of rated white noise ``sigma``
    (N): the one whose output noise is ``target`` (N), but at least ``floor_hz``; 0 (no filter)
    when ``sigma <= target``.

    y_k = y_{k-1} + a (x_k - y_{k-1}) passes white noise with var(y) = a / (2 - a) var(x), so
    var(y) = target^2 needs a = 2 r^2 / (1 + r^2), r = target / sigma; a = 1 - exp(-2 pi f_c T).
    """
    if sigma <= target:
        return 0.0
    r2 = (target / sigma) ** 2
    a = 2.0 * r2 / (1.0 + r2)
    return max(floor_hz, -math.log1p(-a) / (2.0 * math.pi * period))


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

    The step computes on plain floats (3-vectors are lists of 3 floats: numpy's per-call cost
    is several times the arithmetic on vectors this small; the products and sums are numpy's,
    term by term, so the values are the same); each model quantity is evaluated once per step.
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
        self._numdiff = None
        self.set_gains(gains)
        self.q_hat = None
        self._ref_key = self._ref = None  # the last reference and its joint-space image

    def set_gains(self, gains):
        """Take new gains (also mid-episode) and form the constants the step uses."""
        self.g = dict(gains)
        g, T = self.g, self.dt
        # the diagonal gains as their diagonals: Lambda = k I, K_R, and those of (23)-(24)
        self.Lambda = float(g["Lambda"])  # Lambda = k I, by its k
        self.k_d = float(g["k_d"])
        self.K_R = np.broadcast_to(np.asarray(g["K_R"], float), (3,)).tolist()
        self._L_kd = self.Lambda + self.k_d  # Lambda + k_d I (23)
        self._kd_L = self.k_d * self.Lambda  # k_d Lambda (24)
        self.K_F, self.xi, self.xi_bar = float(g["K_F"]), float(g["xi"]), float(g["xi_bar"])
        self.A, self.B, self.beta = float(g["A"]), float(g["B"]), float(g["beta"])
        self._eA = float(np.exp(-self.A * T))  # exact discretisation of the filter (12)
        if self._numdiff is not None:  # "numdiff": the difference's low-pass, running
            self._numdiff.tune(time_constant=self.filter_tc)

    def reset(self, q0):
        """Initial q^ = q(0), v = 0 (docs/papers.md AN3); free motion, w = dF = 0."""
        self.q_hat = np.asarray(q0, float).tolist()  # q^ (23)
        self.v = [0.0] * 3  # v (24)
        self.z = [0.0] * 3  # z = q - q^ (6)
        self.dq_o = [0.0] * 3  # q'_o (15)
        self.w = 0.0  # force filter state (12)
        self.dF = 0.0  # force integral (11)
        self.constrained = False
        # "numdiff": the backward difference of q through a low-pass of time constant filter_tc
        self._numdiff = FilteredDifference(self.dt, time_constant=self.filter_tc)
        self._numdiff.reset(self.q_hat)

    def references(self, x_d, dx_d, ddx_d):
        """q_d = IK(x_d), q'_d = J^-1 x'_d, q''_d = J^-1 (x''_d - J' q'_d) (docs/papers.md AN1),
        lists of 3 floats; a pure function of the pad reference, so the last result is reused
        while the reference holds still (the hold and press phases)."""
        key = tuple(np.asarray(v, float).tolist() for v in (x_d, dx_d, ddx_d))
        if key != self._ref_key:
            arm = self.arm
            x_d, dx_d, ddx_d = (np.array(v) for v in key)
            q_d = arm.ik(x_d - self.offset)
            J = arm.jacobian(q_d)
            dq_d = solve3(J, dx_d)
            # J' q'_d summed row by row (the float order of the references of v0)
            ddq_d = solve3(J, ddx_d - (arm.jacobian_dot(q_d, dq_d) * dq_d).sum(axis=1))
            self._ref_key, self._ref = key, (q_d.tolist(), dq_d.tolist(), ddq_d.tolist())
        return self._ref

    def _estimate(self, q):
        """(q^, q^', q'_o, z) for the measured q: the observer (6), (23), (15) with A2, or, for
        "numdiff", q^ = q, z = 0 and q'_o = q^' = the low-passed backward difference."""
        if self.velocity == "observer":
            L, L_kd = self.Lambda, self._L_kd
            z = [q_i - qh_i for q_i, qh_i in zip(q, self.q_hat, strict=True)]  # (6) z = q - q^
            # (23): q^' = v + (Lambda + k_d) z
            dq_hat = [v_i + L_kd * z_i for v_i, z_i in zip(self.v, z, strict=True)]
            # (15): q'_o = q^' - Lambda z
            dq_o = [dqh_i - L * z_i for dqh_i, z_i in zip(dq_hat, z, strict=True)]
            return self.q_hat, dq_hat, dq_o, z
        dq = self._numdiff.update(q)
        self.q_hat = list(q)
        return q, dq, dq, [0.0] * 3

    def torque(self, q, lam, x_d, dx_d, ddx_d, lam_d, constrained):
        """Joint torques (3,) of (21) for the joint positions ``q`` (3,) and the normal force
        ``lam``; advances the observer (23)-(24), the filter (12) and the integral (11)."""
        q = np.asarray(q, float).tolist()
        T, Lam = self.dt, self.Lambda
        if constrained and not self.constrained:
            self.w, self.dF = 0.0, 0.0  # contact onset: w = 0, dF = 0 (docs/papers.md AN3)
        self.constrained = constrained
        q_d, dq_d, ddq_d = self.references(x_d, dx_d, ddx_d)
        q_hat, dq_hat, dq_o, z = self._estimate(q)
        # the motion terms of (9) and (18), on which Q acts: m = q'_d - Lambda (q^ - q_d),
        # dm = q''_d - Lambda (q^' - q'_d)
        m = [a - Lam * (b - c) for a, b, c in zip(dq_d, q_hat, q_d, strict=True)]
        dm = [a - Lam * (b - c) for a, b, c in zip(ddq_d, dq_hat, dq_d, strict=True)]
        if constrained:
            B, sign = self.B, self.sign
            x, J = self.arm.kinematics(q)  # the tip and the Jacobian's rows, floats
            j = [sign * v for v in J[0]]  # J_phi of phi = sign (x - b) (docs/papers.md A6)
            # J_phi' along q'_o (AN1)
            dj = [sign * v for v in self.arm.jacobian_dot(q, dq_o)[0].tolist()]
            J_plus, dJ_plus = rank1_pinv(j, dj)
            dp = sign * (x[0] + self._offset_x - self.plane)  # (7), p_d = 0
            dlam = lam - lam_d  # (8); lam as the policy tared and low-passed it (module doc)
            phi_f = B * self.w  # (13)
            zeta = -self.A * phi_f + B * dlam  # (14)
            f = -self.beta * dp + self.xi_bar * phi_f + self.xi * self.dF  # force term of (9)
            # (9): Q m + J^+ f = m + J^+ (f - j m)
            f_t = f - dot3(j, m)
            dq_r = [m_i + Jp_i * f_t for m_i, Jp_i in zip(m, J_plus, strict=True)]
            # (18) with p''_d - beta (p' - p'_d) = 0 (p' = 0 by (4)) and Q' = -(J^+' j + J^+ j'):
            # Q dm + J^+ (xi_bar zeta + xi dlam) + Q' m + J^+' f
            #   = dm + J^+ (xi_bar zeta + xi dlam - j dm - j' m) + J^+' (f - j m)
            c = self.xi_bar * zeta + self.xi * dlam - dot3(j, dm) - dot3(dj, m)
            ddq_r = [
                dm_i + Jp_i * c + dJp_i * f_t
                for dm_i, Jp_i, dJp_i in zip(dm, J_plus, dJ_plus, strict=True)
            ]
            lam_f = lam_d + zeta / B - self.K_F * self.dF
            tau_f = [v * lam_f for v in j]  # J_phi^T (...) of (21)
            self.w = self._eA * self.w + (1.0 - self._eA) / self.A * dlam  # (12), exact
            self.dF = self.dF + T * dlam  # (11), rectangle rule
        else:  # free motion: Q = I, J_phi = 0 (docs/papers.md AN3)
            dq_r, ddq_r, tau_f = m, dm, (0.0, 0.0, 0.0)
        # (21): tau = H q''_r + C(q, q'_r) q'_r + D q'_r + g (recursive Newton-Euler, h)
        #             - K_R (q'_o - q'_r) - J_phi^T (...)
        h = self.arm.inverse_dynamics(q, dq_r, ddq_r).tolist()
        tau = [
            h_i - k_i * (a - b) - f_i
            for h_i, k_i, a, b, f_i in zip(h, self.K_R, dq_o, dq_r, tau_f, strict=True)
        ]
        if self.velocity == "observer":  # (23)-(24), forward Euler
            kd_L = self._kd_L
            self.q_hat = [a + T * b for a, b in zip(q_hat, dq_hat, strict=True)]  # q^ += T q^'
            # v += T (q''_r + k_d Lambda z)
            self.v = [a + T * (b + kd_L * e) for a, b, e in zip(self.v, ddq_r, z, strict=True)]
        self.z, self.dq_o = z, dq_o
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
    "force_filter_noise": (0.0, 10.0),
    "force_cutoff_min_hz": (0.01, 50.0),
}

#: the force sensor's additions (module docstring), sized from the rated noise of the nominal
#: conditions: the filtered noise ``force_filter_noise`` (N) and the lowest cut-off (Hz). Tuned
#: on the hardware profile's full schedule (observer, seed 0): fixed cut-offs of 0.5 / 1 / 2 /
#: 5 Hz gave 0.40 / 0.27 / 0.23 / 0.28 N of force RMS error, 0.40 N unfiltered; the 1.41 Hz
#: these gains give the 0.5 N sensor, 0.24 N
SENSOR_GAINS = {"force_filter_noise": 0.1, "force_cutoff_min_hz": 1.0}


class CooperativeObserverPolicy(Policy):
    """Paper 000's decentralised controller-observer for both arms (no velocity measurement).

    Reads ``q``, ``force``, ``x_ref``, ``dx_ref``, ``ddx_ref``, ``force_ref`` and ``constrained``
    from the observation. With ``context.shared_sensor`` both arms use the A465's force. From
    ``context.conditions`` (nominal) it switches on the tare and the force low-pass of the module
    docstring (``tare``, ``force_filter`` and ``force_cutoff`` after ``reset``: None, None, 0
    under the ideal profile).
    """

    default_gains = dict(PAPER_GAINS, **SENSOR_GAINS)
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
        for i, arm in enumerate(context.arms):
            law = CooperativeArmLaw(
                arm.model,
                arm.sign,
                arm.plane,
                arm.pad_offset,
                context.dt,
                self._arm_gains(i + 1),
                velocity=self.velocity,
                filter_tc=self._filter_tc(),
            )
            law.reset(arm.q0)
            self.laws.append(law)
        self.limits = np.concatenate(
            [np.asarray(a.model.torque_limit, float) for a in context.arms]
        )
        self._limits = self.limits.tolist()  # what torque_to_action divides the floats by
        self.shared = context.shared_sensor
        self._diag = context.diagnostics
        # the sensor's additions, from the nominal conditions (module docstring)
        nominal = context.conditions
        self.tare = SensorTare(2) if nominal is not None and nominal.force_bias > 0 else None
        self._faces = [(arm.sign, arm.plane) for arm in context.arms]
        self.force_filter = None
        self._size_force_filter()

    def _size_force_filter(self):
        """The force low-pass for the rated noise of the nominal conditions (none when it is at
        most ``force_filter_noise``); a filter already running keeps its state."""
        nominal, g = self.context.conditions, self.gains
        sigma = 0.0 if nominal is None else nominal.force_noise
        fc = force_cutoff_hz(
            sigma, g["force_filter_noise"], g["force_cutoff_min_hz"], self.context.dt
        )
        self.force_cutoff = fc
        if fc <= 0.0:
            self.force_filter = None
        elif self.force_filter is None:
            self.force_filter = LowPass(self.context.dt, fc)
        else:
            self.force_filter.tune(fc)

    def _filter_tc(self):
        return float(self.gains.get("velocity_filter_tc", 0.02))

    def set_gains(self, **gains) -> None:
        """Also mid-episode (e.g. under the GainSchedule wrapper): the laws take them at once."""
        super().set_gains(**gains)
        for i, law in enumerate(getattr(self, "laws", ())):
            law.filter_tc = self._filter_tc()
            law.set_gains(self._arm_gains(i + 1))
        if getattr(self, "laws", None):
            self._size_force_filter()

    def act(self, obs):
        q, x_ref, dx_ref, ddx_ref = obs["q"], obs["x_ref"], obs["dx_ref"], obs["ddx_ref"]
        lam = np.asarray(obs["force"], float).tolist()
        f_ref = np.asarray(obs["force_ref"], float).tolist()
        constrained = bool(obs["constrained"][0] > 0.5)
        if self.tare is not None:  # free motion, each pad's reference off its face by TARE_GAP
            x = np.asarray(x_ref, float).tolist()
            window = [
                not constrained and sign * (x[3 * i] - plane) > TARE_GAP
                for i, (sign, plane) in enumerate(self._faces)
            ]
            lam = self.tare.update(lam, window)
        if self.force_filter is not None:
            lam = self.force_filter.update(lam)
        tau = []
        for i, law in enumerate(self.laws):
            s = slice(3 * i, 3 * i + 3)
            lam_i = lam[0] if self.shared else lam[i]
            tau.append(
                law.torque(q[s], lam_i, x_ref[s], dx_ref[s], ddx_ref[s], f_ref[i], constrained)
            )
        (law1, law2), (tau1, tau2) = self.laws, tau
        if self._diag is not None:  # write-only diagnostics for the env's log (Fig. 5)
            observer = self.velocity == "observer"
            self._diag(z=law1.z + law2.z if observer else None, dq_o=law1.dq_o + law2.dq_o)
        return torque_to_action(tau1 + tau2, self._limits)  # the lists of both arms, joined


class CooperativeNumdiffPolicy(CooperativeObserverPolicy):
    """The same law with velocities from a filtered backward difference of q (no observer)."""

    default_gains = dict(PAPER_GAINS, **SENSOR_GAINS, velocity_filter_tc=0.02)
    gain_ranges = dict(_RANGES, velocity_filter_tc=(0.0, 1.0))
    velocity = "numdiff"


def make_observer(env, **gains):
    return CooperativeObserverPolicy(env, **gains)


def make_numdiff(env, **gains):
    return CooperativeNumdiffPolicy(env, **gains)
