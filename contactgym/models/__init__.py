"""Plain-numpy models: robots, constraints, projections, trajectories (what a controller may
know), and the plant-side models the envs simulate with (impact plants, teleoperator master)."""

from .arms import (
    ROBOTS,
    AnthropomorphicModel,
    ArmModel,
    CartesianModel,
    PlanarA465Model,
    SliderModel,
)
from .constraints import Circle, Plane, Sphere, surface_from_dict
from .projections import projections, projections_dot, pseudo_inverse

__all__ = [
    "ROBOTS",
    "AnthropomorphicModel",
    "ArmModel",
    "CartesianModel",
    "Circle",
    "Plane",
    "PlanarA465Model",
    "SliderModel",
    "Sphere",
    "projections",
    "projections_dot",
    "pseudo_inverse",
    "surface_from_dict",
]
