"""Free-motion Cartesian laws of paper 002, in Jacobian-transpose form (numpy only).

    PD     (27):  tau = J^T [K_p x~ - K_v x']          + g(q) (+ f^(q'))
    Pascal (34):  tau = J^T [K_p psi(x~) - K_v psi(x')] + g(q) (+ f^(q'))

with x~ = x_d - x and psi(x) = tanh(x) (1 + tanh^{2j}(x))^{1/(2j)} element-wise. The arm envs use
the same laws to approach a surface and to recover a lost contact.
"""

from __future__ import annotations

import numpy as np


def psi(x, j: int = 1):
    """Pascal saturation psi(x) = tanh(x) (1 + tanh(x)^{2j})^{1/(2j)}: odd, increasing, slope 1
    at 0, |psi| < 2^{1/(2j)}."""
    if int(j) != j or j < 1:
        raise ValueError(f"Pascal row j must be a positive integer, got {j!r}")
    t = np.tanh(np.asarray(x, float))
    return t * (1.0 + t ** (2 * j)) ** (1.0 / (2 * j))


def cartesian_force(x_err, x_dot, kp, kv, law: str = "pd", j: int = 1):
    """The task-space force K_p s(x~) - K_v s(x') with s = identity (PD) or psi (Pascal)."""
    kp, kv = np.asarray(kp, float), np.asarray(kv, float)
    if law == "pd":
        return kp * x_err - kv * x_dot
    if law == "pascal":
        return kp * psi(x_err, j) - kv * psi(x_dot, j)
    raise ValueError(f"free-motion law must be 'pd' or 'pascal', got {law!r}")


def jacobian_transpose_torque(
    model, q, dq, x_des, kp, kv, law: str = "pd", j: int = 1, friction_compensation: bool = False
):
    """tau = J^T [K_p s(x_d - x) - K_v s(J q')] + g(q) for a model with fk/jacobian/gravity."""
    J = model.jacobian(q)
    x_err = np.asarray(x_des, float) - model.fk(q)
    tau = J.T @ cartesian_force(x_err, J @ dq, kp, kv, law, j) + model.gravity(q)
    if friction_compensation and hasattr(model, "friction"):
        tau = tau + model.friction(dq)
    return tau


class FreeMotionLaw:
    """A PD or Pascal regulator to a Cartesian set-point, used for approach and recovery.

    Recovery: :meth:`retreat_target` gives the point to return to — the last contact point pushed
    ``depth`` into the surface along the last measured normal (so the tip re-touches it).
    """

    def __init__(self, model, kp, kv, law: str = "pd", j: int = 1):
        self.model = model
        self.kp = np.asarray(kp, float)
        self.kv = np.asarray(kv, float)
        self.law = law
        self.j = j
        cartesian_force(np.zeros(1), np.zeros(1), 1.0, 1.0, law, j)  # validates law and j

    def torque(self, q, dq, x_des):
        return jacobian_transpose_torque(
            self.model, q, dq, x_des, self.kp, self.kv, self.law, self.j
        )

    @staticmethod
    def retreat_target(last_contact_point, last_normal, depth: float = 0.005):
        return np.asarray(last_contact_point, float) - depth * np.asarray(last_normal, float)
