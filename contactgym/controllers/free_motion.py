"""Free-motion Cartesian laws of paper 002, in Jacobian-transpose form (numpy only).

    PD     (27):  tau = J^T [K_p x~ - K_v x']          + g(q) (+ f^(q'))
    Pascal (34):  tau = J^T [K_p psi(x~) - K_v psi(x')] + g(q) (+ f^(q'))

with x~ = x_d - x and psi(x) = tanh(x) (1 + tanh^{2j}(x))^{1/(2j)} element-wise. The arm envs use
the same laws to approach a surface and to recover a lost contact.

Units of the Pascal argument. Paper 002 applies psi to the raw error in whatever unit its software
used (not stated, docs/papers.md A16), so the law depends on the unit. We write the Pascal terms as

    K_p l_p psi(x~ / l_p)   and   K_v l_v psi(x' / l_v)

with the *unit* l_p (m) and l_v (m/s): K_p, K_v keep the meaning of the linearisation at the origin
(slope 1 of psi at 0, so Pascal and PD with equal K have equal linearisations) and the force stays
bounded by 2^{1/(2j)} (K_p l_p + K_v l_v). l_p = l_v = 1 is the paper's law in SI units.
"""

from __future__ import annotations

import numpy as np


def _check_j(j) -> int:
    if isinstance(j, bool) or int(j) != j or j < 1:
        raise ValueError(f"Pascal row j must be a positive integer, got {j!r}")
    return int(j)


def psi(x, j: int = 1):
    """Pascal saturation psi(x) = tanh(x) (1 + tanh(x)^{2j})^{1/(2j)} (34): odd, increasing, slope
    1 at 0, |psi| < 2^{1/(2j)}."""
    j = _check_j(j)
    t = np.tanh(np.asarray(x, float))
    return t * (1.0 + t ** (2 * j)) ** (1.0 / (2 * j))


def psi_bound(j: int = 1) -> float:
    """sup |psi| = 2^{1/(2j)} (the radial saturation level)."""
    return 2.0 ** (1.0 / (2 * _check_j(j)))


def scaled_psi(x, scale, j: int = 1):
    """scale * psi(x / scale): psi evaluated in the unit ``scale`` and returned in SI."""
    scale = np.asarray(scale, float)
    if np.any(~np.isfinite(scale)) or np.any(scale <= 0):
        raise ValueError(f"Pascal unit (scale) must be positive and finite, got {scale!r}")
    return scale * psi(np.asarray(x, float) / scale, j)


def cartesian_force(
    x_err,
    x_dot,
    kp,
    kv,
    law: str = "pd",
    j: int = 1,
    position_scale=1.0,
    velocity_scale=1.0,
):
    """The task-space force K_p s(x~) - K_v s(x') with s = identity (PD, (27)) or the Pascal
    saturation in the units ``position_scale`` / ``velocity_scale`` ((34), module docstring)."""
    kp, kv = np.asarray(kp, float), np.asarray(kv, float)
    if law == "pd":
        return kp * x_err - kv * x_dot  # (27)
    if law == "pascal":
        # (34) with psi applied element-wise
        return kp * scaled_psi(x_err, position_scale, j) - kv * scaled_psi(x_dot, velocity_scale, j)
    raise ValueError(f"free-motion law must be 'pd' or 'pascal', got {law!r}")


def jacobian_transpose_torque(
    model,
    q,
    dq,
    x_des,
    kp,
    kv,
    law: str = "pd",
    j: int = 1,
    friction_compensation: bool = False,
    position_scale=1.0,
    velocity_scale=1.0,
    friction_scale: float = 1.0,
):
    """tau = J^T [K_p s(x_d - x) - K_v s(J q')] + g(q) (+ f^(q')) for a model with
    fk/jacobian/gravity (and ``friction(dq)`` when compensating friction, (27)/(34))."""
    J = model.jacobian(q)
    x_err = np.asarray(x_des, float) - model.fk(q)
    force = cartesian_force(x_err, J @ dq, kp, kv, law, j, position_scale, velocity_scale)
    tau = J.T @ force + model.gravity(q)  # tau = J^T F + g(q)  (9)
    if friction_compensation and hasattr(model, "friction"):
        tau = tau + friction_scale * model.friction(dq)  # + f^(q')
    return tau


class FreeMotionLaw:
    """A PD or Pascal regulator to a Cartesian set-point, used for approach and recovery.

    ``FreeMotionLaw(model, kp, kv, law, j).torque(q, dq, x_des)`` returns the joint torques of
    (27) or (34) with gravity compensation (and the model's friction when
    ``friction_compensation=True`` and the model has ``friction``). ``position_scale`` /
    ``velocity_scale`` are the units the Pascal saturation is evaluated in (module docstring).

    Recovery: :meth:`retreat_target` gives the point to return to — the last contact point pushed
    ``depth`` into the surface along the last measured normal (so the tip re-touches it).
    """

    def __init__(
        self,
        model,
        kp,
        kv,
        law: str = "pd",
        j: int = 1,
        position_scale=1.0,
        velocity_scale=1.0,
        friction_compensation: bool = False,
    ):
        self.model = model
        self.kp = np.asarray(kp, float)
        self.kv = np.asarray(kv, float)
        self.law = law
        self.j = j
        self.position_scale = position_scale
        self.velocity_scale = velocity_scale
        self.friction_compensation = friction_compensation
        # validates law, j and the units
        cartesian_force(np.zeros(1), np.zeros(1), 1.0, 1.0, law, j, position_scale, velocity_scale)

    def torque(self, q, dq, x_des):
        return jacobian_transpose_torque(
            self.model,
            q,
            dq,
            x_des,
            self.kp,
            self.kv,
            self.law,
            self.j,
            self.friction_compensation,
            self.position_scale,
            self.velocity_scale,
        )

    @staticmethod
    def retreat_target(last_contact_point, last_normal, depth: float = 0.005):
        return np.asarray(last_contact_point, float) - depth * np.asarray(last_normal, float)
