"""Paper 003 report: the Figs. 5-8 plots, and the sampled-data check of the baselines on the exact
linear model (the same policy code driving the exact plant instead of PyBullet)."""

from __future__ import annotations

import numpy as np

from ..controllers.impedance import SliderPlant
from ..models.impact import Wall, sampled_response


class _ExactStub:
    """Just enough of an env for a policy: its ``controller_context``."""

    def __init__(self, context):
        self._context = context
        self.unwrapped = self

    def controller_context(self):
        return self._context


def exact_sampled_run(
    factory,
    gains=None,
    K_e=1e6,
    B_e=10.0,
    v0=0.1,
    ff=100.0,
    duration=0.1,
    T=5e-5,
    mass=10.0,
    substeps=1,
):
    """Run a slider baseline ``factory(env, **gains)`` on the exact linear plant sampled at T.

    Returns the response dict of :func:`contactgym.models.impact.sampled_response` plus the
    policy's mass history ``M_d``."""
    wall = Wall(K_e, B_e, 0.0)
    telemetry = {}
    context = {
        "robot": "slider",
        "plant": SliderPlant(mass),
        "dt": T,
        "torque_limit": np.array([1e12]),
        "normal_axis": 0,
        "impedance": {"M_d": [10.0], "B_d": [1.0], "K_d": [0.0], "ff": [ff], "x_ref": [0.0]},
        "ff": ff,
        "velocity_noise": 0.0,
        "acceleration_noise": 0.0,
        "telemetry": telemetry,
    }
    policy = factory(_ExactStub(context), **(gains or {}))
    policy.reset(seed=0)
    state = {"v_prev": v0}
    masses = []

    def controller(k, z, Fc):
        acc = 0.0 if k == 0 else (z[1] - state["v_prev"]) / T
        state["v_prev"] = z[1]
        obs = {
            "position": np.array([z[0]]),
            "velocity": np.array([z[1]]),
            "acceleration": np.array([acc]),
            "force": np.array([-Fc]),
            "normal_force": np.array([Fc]),
            "force_ref": np.array([ff]),
            "time": np.array([k * T]),
        }
        u = float(policy(obs)[0]) * 1e12
        masses.append(telemetry.get("M_d", np.nan))
        return u

    out = sampled_response(controller, mass, wall, v0, duration, T, substeps)
    out["M_d"] = np.asarray(masses)
    return out
