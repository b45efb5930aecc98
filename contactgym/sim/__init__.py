"""The simulation layer: the only code in contactgym that imports pybullet."""

from .bullet import SimulatorError
from .gui import DebugDraw, GuiInput, InputState
from .robot import Robot
from .sensing import ContactReading, ContactSensor, ForceNoise, WristSensor
from .surfaces import ContactParameters, build_surface
from .world import DisplayError, PhysicsSettings, World, display_problem, require_display

__all__ = [
    "ContactParameters",
    "ContactReading",
    "ContactSensor",
    "DebugDraw",
    "DisplayError",
    "ForceNoise",
    "GuiInput",
    "InputState",
    "PhysicsSettings",
    "Robot",
    "SimulatorError",
    "World",
    "WristSensor",
    "build_surface",
    "display_problem",
    "require_display",
]
