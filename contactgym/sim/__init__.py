"""The simulation layer: the only code in contactgym that imports pybullet."""

from .robot import Robot
from .sensing import ContactReading, ContactSensor, ForceNoise, WristSensor
from .surfaces import ContactParameters, build_surface
from .world import PhysicsSettings, World

__all__ = [
    "ContactParameters",
    "ContactReading",
    "ContactSensor",
    "ForceNoise",
    "PhysicsSettings",
    "Robot",
    "World",
    "WristSensor",
    "build_surface",
]
