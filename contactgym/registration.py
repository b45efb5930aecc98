"""Env ids and their entry points; one line per env, added as each env lands."""

from __future__ import annotations

NAMESPACE = "contactgym"

#: env id -> entry point "module:Class"
ENTRY_POINTS: dict[str, str] = {
    "contactgym/Impact-v0": "contactgym.envs.impact:ImpactEnv",
    "contactgym/ArmImpact-v0": "contactgym.envs.impact:ArmImpactEnv",
}
