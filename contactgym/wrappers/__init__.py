"""Action re-parametrisations: controller gains and impedance switching as RL actions."""

from .gain_schedule import GainSchedule
from .impedance_switch import ImpedanceSwitch
from .reset_options import FixedResetOptions

__all__ = ["FixedResetOptions", "GainSchedule", "ImpedanceSwitch"]
