"""Env ids and their entry points; one line per env, added as each env lands."""

from __future__ import annotations

NAMESPACE = "contactgym"

_ENVS = "contactgym.envs"

#: env id -> entry point "module:Class"
ENTRY_POINTS: dict[str, str] = {
    "contactgym/CooperativeGrasp-v0": f"{_ENVS}.cooperative_grasp:CooperativeGraspEnv",
    "contactgym/SurfaceTracking-v0": f"{_ENVS}.surface_tracking:SurfaceTrackingEnv",
    "contactgym/Teleoperation-v0": f"{_ENVS}.teleoperation:TeleoperationEnv",
    "contactgym/Impact-v0": f"{_ENVS}.impact:ImpactEnv",
    "contactgym/ArmImpact-v0": f"{_ENVS}.impact:ArmImpactEnv",
    "contactgym/CartesianRegulation-v0": f"{_ENVS}.cartesian_regulation:CartesianRegulationEnv",
}
