"""Analytic controllers of the four papers, plain numpy (one module per law)."""

from ..models.local_surface import LocalSurfaceEstimator
from .base import Policy, torque_to_action
from .free_motion import FreeMotionLaw, jacobian_transpose_torque, psi

__all__ = [
    "FreeMotionLaw",
    "LocalSurfaceEstimator",
    "Policy",
    "jacobian_transpose_torque",
    "psi",
    "torque_to_action",
]
