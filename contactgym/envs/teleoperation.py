"""Teleoperation-v0: bilateral master-slave teleoperation on an unknown sphere (thesis ch. 4).

## Description
Two robots share one PyBullet world. The **slave**, the spatial A465 (joints 1-3, robot
``a465_spatial``, base at the origin), touches an unknown sphere with its ball tip: centre
(h, j, k) = (0.45, 0, 0.1) m, R = 0.15 m (thesis 5.18), starting at rest at the sphere's top
(0.45, 0, 0.25) (docs/papers.md T16). The **master**, a light Phantom-like 3-DOF arm (robot
``haptic_master``, base at (0, 0.6, 0)), touches nothing. The master's tip maps to the slave's
reference through master forward kinematics, the workspace map and slave inverse kinematics
(thesis 4.5): ``x_s = c_s + scale (x_m - c_m)`` with c_m the master's neutral tip point
(0.13, 0.6, 0.12) and c_s the slave's start point; q_ref = IK_s(x_s), dq_ref = J_s^-1 scale
J_m dq_m. The slave's measured contact force goes back to the master, where it builds the
virtual surface (4.4)-(4.5) and virtual force (4.7).

Operator modes (constructor ``operator``):

| mode | action | master driven by | slave driven by |
|---|---|---|---|
| ``"human"`` (default) | slave torques | human model (4.8)-(4.10) + (4.15) | the agent |
| ``"agent"`` | operator torque on the master | the agent + (4.15) | (4.11), in the env |

The human operator moves the master 7 cm in x (quintic, 0-5 s), then 7 cm in y (5-10 s), z on
the virtual surface, and commands lambda_ds = 2 + sin t; the slave's reference is k lambda_ds,
k = 10 (5.19). T = 1 ms.

The communication channel is part of the env: ``delay_ms`` (constant delay each way, a
multiple of T) and ``packet_loss`` (probability that a sample is dropped, the receiver holding
the last sample it got; drawn from the env's ``np_random`` in each direction).

## Action Space
``Box(-1, 1, (3,), float32)``. ``"human"``: slave joint torques / (150, 200, 100) N m.
``"agent"``: the operator's applied torque on the master joints / (0.5, 0.5, 0.5) N m (this is
-tau_h in the thesis's [4.1] sign). Out-of-range actions are clipped; NaN/inf raise ValueError.

## Observation Space
``Dict`` of float64 Boxes (unbounded), one per field of ``observation_fields``.
``operator="human"`` (what a slave controller may know):

| key | shape | unit | meaning |
|---|---|---|---|
| ``q`` | (3,) | rad | slave joint positions |
| ``dq`` | (3,) | rad/s | slave joint velocities |
| ``force`` | (3,) | N | slave contact force sensor: the force on the tip, world frame |
| ``x_ref`` | (3,) | m | received reference point, slave frame |
| ``dx_ref`` | (3,) | m/s | received reference velocity |
| ``q_ref`` | (3,) | rad | received joint reference IK_s(x_ref) |
| ``dq_ref`` | (3,) | rad/s | received joint velocity reference J_s^-1 dx_ref |
| ``force_ref`` | (1,) | N | received force reference k lambda_ds |
| ``time`` | (1,) | s | simulated time |

``operator="agent"`` (what the operator may know; ``agent_observation_fields``):

| key | shape | unit | meaning |
|---|---|---|---|
| ``q_m`` | (3,) | rad | master joint positions |
| ``dq_m`` | (3,) | rad/s | master joint velocities |
| ``x_m`` | (3,) | m | master tip, world frame |
| ``x_goal`` | (3,) | m | the intended master point (the human model's, z on the virtual surface) |
| ``dx_goal`` | (3,) | m/s | its velocity |
| ``force_feedback`` | (3,) | N | the received slave force |
| ``lambda_v`` | (1,) | N | virtual force (4.7) |
| ``force_cmd`` | (1,) | N | commanded force k lambda_ds |
| ``time`` | (1,) | s | simulated time |

## Rewards
The sum of two terms (``info["reward_terms"]``): ``position`` = -``position_weight`` e_x and
``force`` = -``force_weight`` e_f (defaults 200 1/m and 0.1 1/N: -1 per 5 mm and per 10 N).
``"human"``: e_x is the slave's distance from the received reference projected onto the true
sphere, e_f = |lambda_s - force_ref|. ``"agent"``: e_x from the intended path (mapped to the
slave and projected onto the sphere), e_f = |lambda_s - k lambda_ds|. -100 (term ``unstable``)
if unstable.

## Starting State
Slave at rest at IK_s(0.45, 0, 0.25 - 1e-5) (elbow up): the tip centre on the sphere top at
Bullet's slop depth (1e-5 m), where a rigid contact is at equilibrium, so the contact holds the
tip from the first step (the thesis's slave starts in contact; from phi = 0 the heavy slave fell
through the slop and its landing impulse, ~120 N, broke the contact). With the table's A465
lengths (d1, a2, a3) = (0.33, 0.305, 0.53) m that is q0 = (0, 75.6, -120.7) deg, so no base
offset is needed (the lengths are read through the model; an unreachable start raises
ValueError at reset). ``start_gap`` lifts that point. Master at rest at its neutral point. No
randomness except the packet drops.

## Episode End
Truncated at ``duration`` (15 s: t_f = 10 s, run 15 s, docs/papers.md T14). Terminated with
``info["unstable"]`` if the state is not finite, the tip penetrates the sphere > 1 cm or the
contact force passes ``max_contact_force`` (twice the largest tip force the slave's torque limits
hold at its start pose, about 2.2 kN; ``episode_metrics["implausible_force"]``). A contact
loss does not end the episode (it is counted). Registered with ``max_episode_steps=15000`` (15 s at
1 ms); a longer ``duration`` or a shorter control period needs ``gymnasium.make(...,
max_episode_steps=N)`` with N the episode's length (or -1: no TimeLimit), else ``reset`` raises
``ValueError``; a ``TimeLimit`` cut (``gymnasium.make(..., max_episode_steps=n)``) gets
``info["episode_metrics"]`` of the episode so far.

## Arguments
Declared in ``params`` (validated, read as ``env.params.<name>``): ``operator`` ("human" |
"agent"), ``delay_ms`` (>= 0, a multiple of the 1 ms control period), ``packet_loss`` ([0, 1)),
``duration`` (s), ``workspace_scale`` (> 0), ``master_gains``/``slave_gains`` (overrides of
the published tables of :mod:`contactgym.models.teleoperation`, see their comments: the slave's
``SLAVE_GAINS``, or ``HARDWARE_SLAVE_GAINS`` (k_is = 20000) where the nominal conditions include
the motor dynamics; the master's ``MASTER_GAINS`` for ``"human"``, ``AGENT_MASTER_GAINS`` for
``"agent"`` (w_n = 2e4, k_pv = 0.01, k_Fiv = 0.5), or ``HARDWARE_AGENT_MASTER_GAINS`` (w_n =
9000) where they quantise the master's encoders), ``position_weight``, ``force_weight`` (the
reward), ``render_mode``, ``physics``. Reset options (``reset_options``): ``delay_ms``,
``packet_loss`` (this episode's channel; default the arguments'), ``surface`` ({"kind":
"sphere", "center", "radius"}), ``start_gap`` (m, start the slave that far above the sphere top;
default 0). The channel's delay and loss stay task settings, not conditions: the thesis
simulates no channel (its tau is a differencing delay), so there is no hardware value to give.

### Conditions
``conditions="ideal"`` (default) or ``"hardware"`` (``contactgym/TeleoperationHardware-v0``),
``randomize`` and one argument (and reset option) per condition
(:mod:`contactgym.envs.conditions`; docs/conditions/teleoperation.md has the reasoning and the
hardware results). The ideal profile is the env as it was before the conditions existed.

<conditions table>

- ``motor_dynamics``: the slave's joints get the reflected damping D_n^-1 D_f of (B.15)
  (``jointDamping`` = link damping + 321 N m s/rad); the reflected inertia D_n^-1 D_j is the
  robot table's placeholder (diag(3, 3, 1.5) kg m^2, lumped into the link inertias in both
  profiles, larger than Table B.3's r^2 J_m = 0.903 kg m^2 and coupled into the proximal
  joints as a link inertia is, where a rotor's is diagonal). Not modelled: the armature
  inductance (B.15 has none), voltage limits (none given; the torque limits stand in).
- ``force_noise``, ``force_bias``: :class:`~contactgym.sim.ForceNoise` on the slave's sensor
  (white noise per sample, an offset per episode from the seeded ``np_random``): the
  observation ``force``, the force sent to the master (``force_feedback``) and, with
  ``"agent"``, the env's own slave law read it; ``info["contact_force"]``, the log and the
  metrics keep the true force.
- ``encoder_resolution``: the master's joint positions as its encoders count them
  (:func:`~contactgym.sim.quantise`), for everything the master side computes (virtual surface
  and force, the map to the slave, its own law) and the agent's ``q_m``, ``x_m``. The master's
  velocity stays exact: the human-mode master is the reduced loop of TN8, which assumes (4.15)
  cancels the master's dynamics on its true state. The slave's encoders are taken as exact.
- ``velocity``, ``velocity_cutoff_hz``: the slave's ``dq`` (and the env's slave law's) is the
  encoder difference through a first-order low-pass (:class:`~contactgym.sim.FilteredDifference`).
- The baselines and the env's own laws size their hardware additions from the nominal
  conditions (``env.nominal_conditions``), never from an episode's drawn values: the slave
  law's force low-pass, contact thresholds, reference filter and anti-windup
  (:class:`~contactgym.controllers.teleoperation.SlaveHardware`), the same force reading on the
  master side (:class:`~contactgym.models.teleoperation.ForceReading`), the gain tables above.

Baselines: ``"paper"`` (slave law (4.11)-(4.14), k_vs = 60), ``"paper_low_kvs"`` (k_vs = 10)
and ``"paper_high_kvs"`` (k_vs = 120) for ``operator="human"``; ``"human_operator"`` (the
human model (4.8)-(4.10) as a torque policy on the master) for ``operator="agent"``.

Metrics (``info["episode_metrics"]``): slave_joint_err_max_deg, slave_cart_err_max_mm (slave
vs the received reference projected on the true sphere, whole run), slave_force_err_final_N
(max |lambda_s - force_ref| over the last 20 %), transparency_err_final_N (max |lambda_v -
lambda_s| over the last 20 %, lambda_s the slave's current force), virtual_surface_err_mm (max
distance of the mapped virtual-surface point x_m(t - tau) from the true sphere while in
contact), master_slave_err_max_mm (slave vs the master's current mapped point, shows the
delay), slave_cart_err_transient_mm (max over the first 0.5 s) and
slave_force_err_transient_N (max |lambda_s - force_ref| from the first contact sample to 0.5 s),
contact_losses, unstable, success (stable, no contact loss, final force error < 1 N, Cartesian
error < 1.5 mm).

## Physics
| setting | value |
|---|---|
| physics dt / control T | 0.1 ms / 1 ms (10 physics steps per env step; docs/papers.md C5) |
| solver iterations | 10 |
| contact | rigid (Bullet default ERP/CFM), slop 1e-5 m, restitution 0 |
| friction | 0 (frictionless, as the thesis's simulations) |
| gravity | (0, 0, -9.81) m/s^2 for both robots |
| slave tip | 12 mm ball; the sphere body has radius R - 12 mm so phi(tip centre) = 0 at contact |
| contact force | ``getContactPoints`` sum (normal + friction) on the tip, after the last substep |

Every law runs once per control period T = 1 ms with a zero-order hold: the slave law, the
master law (4.15), the virtual surface and force (4.4)-(4.7), the human model, the channel and
the workspace map; PyBullet integrates both robots on the 0.1 ms grid with the torques held.
The master follows the reduced closed loop of docs/papers.md TN8 in ``"human"`` mode, evaluated
once per T (that ODE is written for the sampled master law; its normal rate is solved for
lambda_v at t + T): the env applies the torque Y_m theta_m = H_m a + C_m dq + D_m dq + g_m
(PyBullet's exact inverse dynamics of the master, the thesis's perfect-model assumption) with
a = (dq_cmd - dq_m)/T, held over the 10 substeps, so the master's velocity at t + T is the
reduced ODE's up to the change of H_m within one period. In ``"agent"`` mode the master gets
the operator's torque plus (4.15) with the non-causal inertia term dropped (docs/papers.md T19):
C_m dq + D_m dq + g_m - J_phiv^T (k_pv dl_vs + k_Fiv dF_vs), held over the period.

## Rendering
Slave, sphere and the small master beside them (``camera``). ``playback_speed = 1.0``: real
time, in the GUI (the pace ``python -m contactgym.teleop`` needs, where a person drives the
master) and in videos (``render_mode="rgb_array_list"``, 30 fps): a frame every 33 ms of
simulated time, every 33rd control step; the 15 s episode is a 15 s clip.

## Version History
* v0: initial release. Retuned (same id) when the A465 table gained the reflected motor inertia:
  start at the slop depth, normal-only pre-load, k_ps = 4000, k_is = 3000, agent-mode master gains.
  Plant moved (same id) from 1 ms to 0.1 ms physics steps under the unchanged 1 ms control
  period (throughput, README: the env's per-step Python work over 10 physics steps); figures
  re-measured.
* Same id, on the declarative env skeleton: every evaluation figure bitwise unchanged; unknown
  arguments raise ``ValueError`` (was ``TypeError``); reward weights are arguments with the old
  constants as defaults and ``info["reward_terms"]`` holds the terms: params
  ``position_weight``/``force_weight`` (rewards may differ by <= 1e-14); the operator model
  holds the master where the intended point leaves its reach instead of raising (a zero-torque
  slave no longer stops the episode at 2.4 s).
* Same id, with conditions (ideal profile = the previous env; every ideal evaluation figure
  bitwise unchanged): ``conditions``, ``randomize``, ``motor_dynamics``, ``force_noise``,
  ``force_bias``, ``encoder_resolution``, ``velocity``, ``velocity_cutoff_hz`` are new
  arguments and reset options (no argument renamed); the slave's gain table gains
  ``force_cutoff_hz``, ``reference_cutoff_hz``, ``contact_sigmas`` and the master's
  ``force_cutoff_hz``, ``contact_sigmas`` (inactive under ideal conditions); the hardware
  profile is ``contactgym/TeleoperationHardware-v0``.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from functools import partial
from operator import mul

import numpy as np

from ..metrics import contact_losses, tail
from ..models.arms import AnthropomorphicModel, haptic_master_spec, spatial_a465_spec
from ..models.constraints import Sphere, surface_from_dict
from ..models.teleoperation import (
    MASTER_GAINS,
    SLAVE_GAINS,
    Channel,
    HumanIntent,
    MasterSide,
    WorkspaceMap,
    master_gains,
    slave_gains,
    slave_motor_damping,
)
from ..sim import (
    ContactParameters,
    ContactSensor,
    FilteredDifference,
    ForceNoise,
    PhysicsSettings,
    Robot,
    build_surface,
    quantise,
)
from .base import ContactEnv, resolve_factory, torque_action_space
from .conditions import Condition, Range, condition_table_md
from .schema import Column, ControllerContext, Field, Param

__all__ = [
    "CONDITIONS",
    "TeleoperationContext",
    "TeleoperationEnv",
    "evaluation_cases",
    "robustness_cases",
]

SPHERE = {"kind": "sphere", "center": [0.45, 0.0, 0.1], "radius": 0.15}  # thesis 5.18
SLAVE_BASE = (0.0, 0.0, 0.0)
MASTER_BASE = (0.0, 0.6, 0.0)
MASTER_NEUTRAL_LOCAL = (0.13, 0.0, 0.12)  # master tip at the start, in its base frame
FORCE_SCALE = 10.0  # k (5.19)
TRANSIENT_S = 0.5  # length of the contact-establishment transient in the metrics (s)
PLANT_SUBSTEPS = 10  # physics steps per 1 ms control period (docs/papers.md C5)


@dataclass(frozen=True)
class TeleoperationContext(ControllerContext):
    """What a baseline may know of Teleoperation-v0 (never the true sphere). ``torque_limit`` is
    the action scaling of the robot the action drives: the slave's (``"human"``) or the
    master's (``"agent"``)."""

    #: "human" (the action drives the slave) or "agent" (it drives the master)
    operator: str
    #: the slave's model (spatial A465, base at the origin)
    slave_model: AnthropomorphicModel
    #: the master's model (haptic master, base at (0, 0.6, 0))
    master_model: AnthropomorphicModel
    #: slave joint torque per unit action (N m)
    slave_torque_limit: np.ndarray
    #: master joint torque per unit action (N m)
    master_torque_limit: np.ndarray
    #: the known contact point the slave starts at (Assumption 3.1), (3,) m
    start_point: np.ndarray
    #: the approach direction (from above), used until a force is felt, (3,)
    normal0: np.ndarray
    #: tau / T of the local surface estimate (4.4)/(5.1): tau = T (docs/papers.md TN10)
    surface_delay_steps: int
    #: k of (5.19): the slave's force reference is k lambda_ds
    force_scale: float
    #: the master tip's neutral point, mapped onto ``start_point``, (3,) m
    master_neutral: np.ndarray
    #: slave m per master m of the workspace map (4.5)
    workspace_scale: float


def _gain_overrides(table: dict, value) -> dict:
    """``value`` as a dict of gain overrides of ``table`` (names of the table, numbers >= 0)."""
    if not isinstance(value, dict):
        raise ValueError("not a dict")
    out = {}
    for name, v in value.items():
        if name not in table:
            raise ValueError(f"unknown gain {name!r}; valid: {sorted(table)}")
        try:
            out[name] = float(v)
        except (TypeError, ValueError):
            raise ValueError(f"gain {name!r} is not a number") from None
        if not (math.isfinite(out[name]) and out[name] >= 0):
            raise ValueError(f"gain {name!r} must be finite and >= 0")
    return out


def _sphere(value) -> Sphere:
    surface = surface_from_dict(value)
    if not isinstance(surface, Sphere):
        raise ValueError(f"Teleoperation-v0 needs a sphere surface, got {surface.kind!r}")
    return surface


#: The conditions of Teleoperation-v0 (docs/conditions/teleoperation.md has the reasoning). The
#: ideal profile is the env as it was before conditions existed; the hardware one is the thesis's
#: S3 with the slave's motors (App. B sec. 1.3) and real sensors on both sides.
CONDITIONS = (
    Condition(
        "motor_dynamics",
        False,
        True,
        source="thesis S3 (sec. 5.2.2) includes the slave's motor dynamics; App. B (B.15), "
        "(B.36)-(B.39), Table B.3: reflected damping r^2 (f_m + K_a K_b / R_a) = 321 N m s/rad "
        "per joint (assumption: Table B.3's shoulder/elbow motor on the waist too)",
    ),
    Condition(
        "force_noise",
        0.0,
        0.5,
        Range(0.0, 1.0),
        source="assumption: a JR3-class 6-axis sensor (the thesis's E1 sensor) read at 1 kHz, "
        "0.5 N per axis (docs/papers.md T26: 0.5-1 N)",
    ),
    Condition(
        "force_bias",
        0.0,
        0.3,
        Range(0.0, 0.5),
        source="assumption: the offset left after taring the sensor off contact, per axis",
    ),
    Condition(
        "encoder_resolution",
        0.0,
        1.5e-4,
        Range(0.0, 3e-4),
        source="assumption: a Phantom-class master (about 0.03 mm nominal tip resolution over "
        "its 0.2 m reach): 1.5e-4 rad per count, on the master's joints",
    ),
    Condition(
        "velocity",
        "exact",
        "filtered",
        source="thesis sec. 5.1.1: the A465's velocities came from numerical differentiation "
        "(docs/papers.md T26); assumed for the slave in S3",
    ),
    Condition(
        "velocity_cutoff_hz",
        100.0,
        100.0,
        source="assumption: a 100 Hz first-order filter on the slave's encoder differences "
        "(unused while velocity='exact')",
    ),
)

_DELAY = dict(low=0.0, unit="ms", doc="constant channel delay each way, a multiple of T")
_LOSS = dict(low=0.0, high=1.0, open_high=True, doc="probability that a sample is dropped")


class TeleoperationEnv(ContactEnv):
    __doc__ = __doc__
    condition_table = CONDITIONS

    physics = PhysicsSettings(
        dt=1e-3 / PLANT_SUBSTEPS, steps_per_control=PLANT_SUBSTEPS, solver_iterations=10
    )
    action_floats = True  # _apply_action takes the action's floats
    baselines = {
        "paper": "contactgym.controllers.teleoperation:make_paper",
        "paper_low_kvs": "contactgym.controllers.teleoperation:make_paper_low_kvs",
        "paper_high_kvs": "contactgym.controllers.teleoperation:make_paper_high_kvs",
        "human_operator": "contactgym.controllers.teleoperation:make_human_operator",
    }
    #: the slave's law, the "paper" baseline's, which the env runs itself with operator="agent"
    #: (named like the baselines: envs compose controllers without importing them)
    slave_law = "contactgym.controllers.teleoperation:SlaveLaw"
    camera = {"eye": (1.3, -0.9, 0.9), "target": (0.3, 0.3, 0.2), "up": (0.0, 0.0, 1.0)}
    playback_speed = 1.0

    params = (
        Param(
            "operator",
            "human",
            kind="str",
            choices=("human", "agent"),
            doc="who the action is: the slave's controller or the operator at the master",
        ),
        Param("delay_ms", 0.0, **_DELAY),
        Param("packet_loss", 0.0, **_LOSS),
        Param("duration", 15.0, low=0.0, open_low=True, unit="s", doc="episode length"),
        Param(
            "workspace_scale",
            1.0,
            low=0.0,
            open_low=True,
            doc="slave m per master m of the workspace map (4.5)",
        ),
        Param(
            "master_gains",
            None,
            kind="any",
            optional=True,
            check=partial(_gain_overrides, MASTER_GAINS),
            doc="a dict of overrides of the master gains (MASTER_GAINS' names, numbers >= 0)",
        ),
        Param(
            "slave_gains",
            None,
            kind="any",
            optional=True,
            check=partial(_gain_overrides, SLAVE_GAINS),
            doc="a dict of overrides of SLAVE_GAINS (its names, numbers >= 0)",
        ),
        Param(
            "position_weight",
            200.0,
            low=0.0,
            unit="1/m",
            doc="reward weight of the Cartesian error (term 'position')",
        ),
        Param(
            "force_weight",
            0.1,
            low=0.0,
            unit="1/N",
            doc="reward weight of the force error (term 'force')",
        ),
    )
    reset_options = (
        Param("delay_ms", 0.0, **_DELAY),
        Param("packet_loss", 0.0, **_LOSS),
        Param(
            "surface",
            SPHERE,
            kind="any",
            check=_sphere,
            doc="a sphere {'kind': 'sphere', 'center': (x, y, z), 'radius': R} (m)",
        ),
        Param("start_gap", 0.0, low=0.0, unit="m", doc="start the slave this far above the top"),
    )
    observation_fields = (
        Field("q", 3, "rad", "slave joint positions"),
        Field("dq", 3, "rad/s", "slave joint velocities"),
        Field("force", 3, "N", "slave contact force sensor: the force on the tip, world frame"),
        Field("x_ref", 3, "m", "received reference point, slave frame"),
        Field("dx_ref", 3, "m/s", "received reference velocity"),
        Field("q_ref", 3, "rad", "received joint reference IK_s(x_ref)"),
        Field("dq_ref", 3, "rad/s", "received joint velocity reference J_s^-1 dx_ref"),
        Field("force_ref", 1, "N", "received force reference k lambda_ds"),
        Field("time", 1, "s", "simulated time"),
    )
    #: the observation with operator="agent" (``_setup`` picks it)
    agent_observation_fields = (
        Field("q_m", 3, "rad", "master joint positions"),
        Field("dq_m", 3, "rad/s", "master joint velocities"),
        Field("x_m", 3, "m", "master tip, world frame"),
        Field("x_goal", 3, "m", "the intended master point (z on the virtual surface)"),
        Field("dx_goal", 3, "m/s", "its velocity"),
        Field("force_feedback", 3, "N", "the received slave force"),
        Field("lambda_v", 1, "N", "virtual force (4.7)"),
        Field("force_cmd", 1, "N", "commanded force k lambda_ds"),
        Field("time", 1, "s", "simulated time"),
    )
    log_columns = (
        Column("t", (), "s", "time"),
        Column("lambda_s", (), "N", "slave normal force"),
        Column("force_ref", (), "N", "force reference the slave received"),
        Column("force_cmd", (), "N", "commanded force k lambda_ds at the master"),
        Column("lambda_v", (), "N", "virtual force (4.7)"),
        Column("in_contact", (), "", "slave in contact (1/0)"),
        Column("master_contact", (), "", "the master side sees a force (1/0)"),
        Column("q_s", (3,), "rad", "slave joint positions"),
        Column("x_s", (3,), "m", "slave tip"),
        Column("x_ref", (3,), "m", "reference point the slave received"),
        Column("x_target", (3,), "m", "x_ref projected onto the true sphere"),
        Column("x_m", (3,), "m", "master tip"),
        Column("x_m_mapped", (3,), "m", "master tip mapped to the slave (4.5): the reference sent"),
        Column("x_goal_m", (3,), "m", "intended master point"),
        Column("virtual_point_m", (3,), "m", "virtual-surface point x_m(t - tau) (4.4)"),
    )

    # ----------------------------------------------------------------- set-up
    def _setup(self):
        p = self.params
        self.operator = p.operator
        self._human = p.operator == "human"
        if not self._human:
            self.observation_fields = self.agent_observation_fields
        self.delay_ms, self.packet_loss = p.delay_ms, p.packet_loss
        self.delay_steps = self._delay_steps(p.delay_ms, "argument")
        self.duration = p.duration
        self.workspace_scale = p.workspace_scale
        self._reward_weights = (p.position_weight, p.force_weight)
        defaults = master_gains(p.operator, self.nominal_conditions)
        self.master_gains = {**defaults, **(p.master_gains or {})}
        self.slave_gains = {**slave_gains(self.nominal_conditions), **(p.slave_gains or {})}

        self.slave_model = AnthropomorphicModel(spatial_a465_spec(), base_xyz=SLAVE_BASE)
        self.master_model = AnthropomorphicModel(haptic_master_spec(), base_xyz=MASTER_BASE)
        self.tip_radius = float(self.slave_model.spec.extra["tip_radius"])
        self.master_neutral = np.asarray(MASTER_BASE) + np.asarray(MASTER_NEUTRAL_LOCAL)
        self.action_space = torque_action_space(3)

    def _delay_steps(self, delay_ms: float, where: str) -> int:
        """delay_ms in control periods; ValueError unless a multiple of the period."""
        T = self.settings.control_dt
        steps = int(round(delay_ms * 1e-3 / T))
        if abs(steps * T * 1e3 - delay_ms) > 1e-6:
            raise ValueError(
                f"{where} 'delay_ms' must be a multiple of the control period {T * 1e3:g} ms, "
                f"got {delay_ms!r}"
            )
        return steps

    def _build(self, options):
        T = self.settings.control_dt
        delay_steps = self.delay_steps
        if "delay_ms" in options:
            delay_steps = self._delay_steps(options["delay_ms"], "reset option")
        loss = options.get("packet_loss", self.packet_loss)
        surface = options["surface"] if "surface" in options else _sphere(SPHERE)
        self.surface = surface
        gap = options.get("start_gap", 0.0)
        self.start_point = surface.center + np.array([0.0, 0.0, surface.radius + gap])
        self.map = WorkspaceMap(self.master_neutral, self.start_point, self.workspace_scale)
        self._sphere = (tuple(surface.center.tolist()), surface.radius)

        w = self.world
        # the tip rests at Bullet's slop depth, where a rigid contact is at equilibrium
        rest = self.start_point - self.settings.contact_slop * np.array([0.0, 0.0, 1.0])
        try:
            q_s0 = self.slave_model.ik(rest)
        except ValueError:
            raise ValueError(
                f"reset options 'surface' and 'start_gap' must put the slave's start point "
                f"within its reach, got the start point {self.start_point.tolist()}"
            ) from None
        q_m0 = self.master_model.ik(self.master_neutral)
        self.slave = Robot(w, "a465_spatial", SLAVE_BASE, q0=q_s0)
        c = self.conditions
        if c.motor_dynamics:
            # App. B (B.15): the motors' reflected damping D_n^-1 D_f joins the link damping D
            # (PyBullet's jointDamping replaces the URDF value); the reflected inertia
            # D_n^-1 D_j is the table's placeholder, lumped into the links (Physics)
            self.slave.set_joint_damping(self.slave.damping + slave_motor_damping())
        # the slave's F/T sensor (noise drawn per sample, offset once per episode) and encoders
        self.force_sensor = ForceNoise(sigma=c.force_noise, bias_std=c.force_bias)
        self.force_offset = self.force_sensor.draw_bias(self.np_random)
        self.velocity_filter = None
        if c.velocity == "filtered":
            self.velocity_filter = FilteredDifference(T, c.velocity_cutoff_hz)
            self.velocity_filter.reset(q_s0.tolist())
        self.master_resolution = c.encoder_resolution
        self.max_contact_force = self.FORCE_BOUND_FACTOR * self.slave_model.max_tip_force(q_s0)
        self.master = Robot(w, "haptic_master", MASTER_BASE, q0=q_m0)
        self.sphere_body = build_surface(w, surface, self.tip_radius, ContactParameters())
        self.sensor = ContactSensor(w, self.slave.body, self.slave.tip_link, self.sphere_body)

        rng = self.np_random
        self.ch_sm = Channel(delay_steps, loss, rng)  # slave -> master: f_e (3)
        self.ch_ms = Channel(delay_steps, loss, rng)  # master -> slave: x, dx, q, dq, k l_ds
        self.ch_sm.reset(np.zeros(3))
        lam0 = FORCE_SCALE * HumanIntent.force(0.0)
        self.ch_ms.reset(
            (*self.start_point.tolist(), 0.0, 0.0, 0.0, *q_s0.tolist(), 0.0, 0.0, 0.0, lam0)
        )

        self.normal0 = np.array([0.0, 0.0, 1.0])  # known approach direction (from above)
        self.master_side = MasterSide(
            self.master_model, T, self.master_gains, FORCE_SCALE, conditions=self.nominal_conditions
        )
        self.master_side.reset(self.master_neutral, self.normal0)
        self.intent = HumanIntent(self.master_neutral, 0.07, 0.07)
        self.internal_slave = None
        if not self._human:
            self.internal_slave = resolve_factory(self.slave_law)(
                self.slave_model,
                T,
                self.slave_gains,
                self.start_point,
                self.normal0,
                conditions=self.nominal_conditions,
            )
        self._master_tau = np.zeros(3)
        self._zeros3 = np.zeros(3)

    # -------------------------------------------------------------------- one sample
    def _observe(self):
        """Read both robots, run the master side, the workspace map and the channel (once per
        sample)."""
        T, t = self.settings.control_dt, self.world.time
        q_s, dq_s = self.slave.state()
        self.contact_reading = reading = self.sensor.read()
        q_m, dq_m = self.master.state()
        ms = self.master_side
        # what the sensors report (the ideal profile: the simulator's values)
        force = reading.force
        if self.force_sensor.active:
            force = self.force_sensor.apply(force, self.force_offset, self.np_random)
        if self.velocity_filter is not None:
            dq_s = np.array(self.velocity_filter.update(q_s.tolist()))
        if self.master_resolution > 0:
            q_m = np.array(quantise(q_m.tolist(), self.master_resolution))

        # slave -> master: the measured force; virtual surface and force (4.4)-(4.7)
        f_recv = self.ch_sm.transmit(force)
        ms.sense(q_m, dq_m, f_recv)
        lam_cmd = FORCE_SCALE * HumanIntent.force(t)  # k lambda_ds (5.19)
        ms.update_force_integrals(lam_cmd)
        x_goal, dx_goal = self.intent.point(t, ms.estimator.delayed_point, ms.estimator.normal)
        if self._human:
            # the reduced master loop (docs/papers.md TN8): Y_m theta_m with the acceleration
            # that reaches its velocity at t + T
            try:
                q_d, dq_d = self.master_model.ik_velocity(x_goal, dx_goal)
            except (ValueError, np.linalg.LinAlgError):
                # the intended point left the master's reach (the virtual surface tilted far,
                # e.g. under a slave that falls): the operator holds the master where it is
                q_d, dq_d = q_m, self._zeros3
            dq_next = ms.human_velocity(q_m, q_d, dq_d, lam_cmd)
            self._master_tau = self.master.inverse_dynamics(q_m, dq_m, (dq_next - dq_m) / T)
        else:
            comp = self.master.inverse_dynamics(q_m, dq_m, self._zeros3)
            self._master_tau = comp + ms.feedback_torque()  # (4.15), inertia term dropped

        # master -> slave: the mapped reference (4.5) and k lambda_ds
        x_ref = self.map.to_slave(ms.x)
        dx_ref = self.map.velocity_to_slave(ms.dx)
        try:
            q_ref, dq_ref = self.slave_model.ik_velocity(x_ref, dx_ref)
            joint_ref = (*q_ref.tolist(), *dq_ref.tolist())
        except (ValueError, np.linalg.LinAlgError):
            joint_ref = (*self.ch_ms.held[6:9], 0.0, 0.0, 0.0)  # out of reach: hold
        # the packet: x_ref, dx_ref, q_ref, dq_ref, k lambda_ds (13 floats)
        recv = self.ch_ms.transmit((*x_ref.tolist(), *dx_ref.tolist(), *joint_ref, lam_cmd))
        self._sample = (t, q_s, x_ref, x_goal, lam_cmd, recv)  # for the log (_after_step)
        if self._human:
            return {
                "q": q_s,
                "dq": dq_s,
                "force": force,
                "x_ref": recv[0:3],
                "dx_ref": recv[3:6],
                "q_ref": recv[6:9],
                "dq_ref": recv[9:12],
                "force_ref": recv[12],
                "time": t,
            }
        self._slave_in = (q_s, dq_s, force, recv[0:3], recv[3:6], recv[12])
        return {
            "q_m": q_m,
            "dq_m": dq_m,
            "x_m": ms.x,
            "x_goal": x_goal,
            "dx_goal": dx_goal,
            "force_feedback": f_recv,
            "lambda_v": ms.lam_v,
            "force_cmd": lam_cmd,
            "time": t,
        }

    def _apply_action(self, a: list):
        if self._human:
            # the slave's torques a * torque_limit
            self.slave.set_torques(list(map(mul, a, self.slave_model.torque_limit.tolist())))
            self.master.set_torques(self._master_tau)
            return
        limit = self.slave_model.torque_limit
        tau_s = self.internal_slave.torque(*self._slave_in)  # (4.11), the env's own slave
        self.slave.set_torques(np.clip(tau_s, -limit, limit))
        # the operator's torques a * torque_limit on the master, added to its law's
        self.master.set_torques(np.multiply(a, self.master_model.torque_limit) + self._master_tau)

    def _on_sphere(self, x) -> tuple:
        """The true sphere's point nearest x: c + (R / ||x - c||) (x - c), 3 floats."""
        (h1, h2, h3), radius = self._sphere
        d1, d2, d3 = x[0] - h1, x[1] - h2, x[2] - h3
        k = radius / math.sqrt(d1 * d1 + d2 * d2 + d3 * d3)
        return h1 + k * d1, h2 + k * d2, h3 + k * d3

    def _after_step(self, obs):
        """Log the sample; the errors of the reward and of the success test."""
        t, q_s, x_mapped, x_goal_m, lam_cmd, recv = self._sample
        reading, ms = self.contact_reading, self.master_side
        x_s = self.slave_model.fk(q_s)
        x_ref, force_ref, lam_s = recv[0:3], recv[12], reading.normal_force
        x_target = self._on_sphere(x_ref)
        self.log.append(
            t=t,
            lambda_s=lam_s,
            force_ref=force_ref,
            force_cmd=lam_cmd,
            lambda_v=ms.lam_v,
            in_contact=reading.in_contact,
            master_contact=ms.contact,
            q_s=q_s,
            x_s=x_s,
            x_ref=x_ref,
            x_target=x_target,
            x_m=ms.x,
            x_m_mapped=x_mapped,
            x_goal_m=x_goal_m,
            virtual_point_m=ms.estimator.delayed_point,
        )
        x_s = x_s.tolist()
        self._errors = self._slave_errors = (math.dist(x_s, x_target), abs(lam_s - force_ref))
        if not self._human:
            # the intended path, mapped and projected onto the true sphere (the agent's reward)
            x_goal = self._on_sphere(self.map.to_slave(x_goal_m).tolist())
            self._errors = (math.dist(x_s, x_goal), abs(lam_s - lam_cmd))

    def _reward_terms(self, obs):
        ex, ef = self._errors
        w_x, w_f = self._reward_weights
        return {"position": -w_x * ex, "force": -w_f * ef}

    def _is_success(self):
        ex, ef = self._slave_errors
        return bool(self.contact_reading.in_contact and ef < 1.0 and ex < 1.5e-3)

    # ------------------------------------------------------------------ the episode
    def _derived_log(self, log):
        """The logged samples plus the virtual-surface point mapped to the slave
        (virtual_point) and its distance from the true sphere (virtual_err), the intended path
        mapped and projected onto the sphere (x_goal_mapped), the slave's joint target
        IK_s(x_target) (q_target, NaN out of reach) and the packets each channel dropped
        (channel_dropped)."""
        center, radius = self.surface.center, self.surface.radius
        to_slave = self.map.to_slave
        vp = [to_slave(x) for x in log["virtual_point_m"]]
        vp = log["virtual_point"] = np.array(vp, float).reshape(-1, 3)
        goal = [self._on_sphere(to_slave(x).tolist()) for x in log["x_goal_m"]]
        log["x_goal_mapped"] = np.array(goal, float).reshape(-1, 3)
        log["virtual_err"] = np.abs(np.linalg.norm(vp - center, axis=1) - radius)
        q_target = np.full_like(log["x_target"], np.nan)
        for i, x in enumerate(log["x_target"]):
            try:
                q_target[i] = self.slave_model.ik(x)
            except ValueError:
                pass  # out of reach: NaN
        log["q_target"] = q_target
        log["channel_dropped"] = np.array([self.ch_sm.dropped, self.ch_ms.dropped], float)
        return log

    def _episode_metrics(self, unstable):
        log = self.episode_log
        if len(log["t"]) == 0:
            nan = float("nan")
            return {
                "slave_joint_err_max_deg": nan,
                "slave_cart_err_max_mm": nan,
                "slave_force_err_final_N": nan,
                "transparency_err_final_N": nan,
                "virtual_surface_err_mm": nan,
                "master_slave_err_max_mm": nan,
                "slave_cart_err_transient_mm": nan,
                "slave_force_err_transient_N": nan,
                "contact_losses": 0,
                "unstable": bool(unstable),
                "success": False,
            }
        jerr = np.degrees(np.max(np.abs(log["q_s"] - log["q_target"]), axis=1))
        cerr = np.linalg.norm(log["x_s"] - log["x_target"], axis=1) * 1e3
        ms_err = np.linalg.norm(log["x_s"] - log["x_m_mapped"], axis=1) * 1e3
        f_err = tail(np.abs(log["lambda_s"] - log["force_ref"]))
        tr_err = tail(np.abs(log["lambda_v"] - log["lambda_s"]))
        # transient (contact establishment, first 0.5 s): where k_vs shows its trade-off
        early = log["t"] <= TRANSIENT_S
        touched = np.flatnonzero(log["in_contact"] > 0.5)
        first = touched[0] if touched.size else len(early)
        f_all = np.abs(log["lambda_s"] - log["force_ref"])
        f_tr = f_all[first:][early[first:]]
        mc = log["master_contact"] > 0.5
        v_err = log["virtual_err"][mc] * 1e3 if mc.any() else np.array([np.nan])
        m = {
            "slave_joint_err_max_deg": float(np.nanmax(jerr)),
            "slave_cart_err_max_mm": float(np.max(cerr)),
            "slave_force_err_final_N": float(np.max(f_err)),
            "transparency_err_final_N": float(np.max(tr_err)),
            "virtual_surface_err_mm": float(np.max(v_err)),
            "master_slave_err_max_mm": float(np.max(ms_err)),
            "slave_cart_err_transient_mm": float(np.max(cerr[early])),
            "slave_force_err_transient_N": float(np.max(f_tr)) if f_tr.size else float("nan"),
            "contact_losses": contact_losses(log["in_contact"] > 0.5),
            "unstable": bool(unstable),
        }
        m["success"] = bool(
            not unstable
            and m["contact_losses"] == 0
            and m["slave_force_err_final_N"] < 1.0
            and m["slave_cart_err_max_mm"] < 1.5
        )
        return m

    def controller_context(self) -> TeleoperationContext:
        slave_limit = self.slave_model.torque_limit.copy()
        master_limit = self.master_model.torque_limit.copy()
        return TeleoperationContext(
            dt=self.settings.control_dt,
            torque_limit=(slave_limit if self._human else master_limit).copy(),
            operator=self.operator,
            slave_model=self.slave_model,
            master_model=self.master_model,
            slave_torque_limit=slave_limit,
            master_torque_limit=master_limit,
            start_point=self.start_point.copy(),
            normal0=self.normal0.copy(),
            surface_delay_steps=1,
            force_scale=FORCE_SCALE,
            master_neutral=self.master_neutral.copy(),
            workspace_scale=self.workspace_scale,
            conditions=self.nominal_conditions,
        )


#: The bars of the hardware runs (Teleoperation-v0 with ``conditions="hardware"``): the thesis's
#: S3 figures for the position, which its S3 reports with the slave's motors (sec. 5.2.2), and our
#: bar for the force, which the sensor's rated offset (0.3 N per axis) and noise keep off zero.
HARDWARE_BARS = {
    "slave_joint_err_max_deg": 0.5,
    "slave_cart_err_max_mm": 1.5,
    "slave_force_err_final_N": 2.0,
    "contact_losses": 0,
}


def evaluation_cases(quick: bool = False) -> list[dict]:
    """The thesis's S3 run with its three k_vs values, the channel degradation runs, and the S3
    run under the hardware conditions (``"conditions": "hardware"``: the evaluation runs it on
    the hardware profile). No ``_nopreload`` variant: the start holds nothing a real slave could
    not have (it rests on the known contact point of Assumption 3.1, the normal integrator is
    pre-loaded from the gravity model and the known approach normal, and the first sample reads
    no force: Bullet creates the contact in the first step)."""
    duration = 2.0 if quick else 15.0
    paper_s3 = {
        "slave_joint_err_max_deg": 0.5,
        "slave_cart_err_max_mm": 1.5,
        "slave_force_err_final_N": "lambda_s -> 10 lambda_ds (error near zero)",
        "transparency_err_final_N": "lambda_v -> lambda_s (error near zero)",
        "virtual_surface_err_mm": "sphere reconstructed 'efficiently', small error",
        "contact_losses": 0,
    }
    cases = []
    for baseline, label in (
        ("paper_low_kvs", "k_vs low"),
        ("paper", "k_vs mid"),
        ("paper_high_kvs", "k_vs high"),
    ):
        cases.append(
            {
                "scenario": f"S3 teleoperation, {label}",
                "baseline": baseline,
                "env_kwargs": {"duration": duration},
                "reset_options": {},
                "seeds": [0],
                "paper": dict(paper_s3)
                if baseline == "paper"
                else {"qualitative": "larger k_vs: better position, worse force"},
            }
        )
    cases.append(
        {
            "scenario": "S3 operator='agent', human model (4.8) as the operator policy",
            "baseline": "human_operator",
            "env_kwargs": {"duration": duration, "operator": "agent"},
            "reset_options": {},
            "seeds": [0],
            "paper": dict(paper_s3),
        }
    )
    channel = [(0, 0.1), (10, 0.0), (10, 0.1), (50, 0.0), (50, 0.1)]
    if quick:
        channel = [(10, 0.1), (50, 0.1)]
    for delay, loss in channel:
        cases.append(
            {
                "scenario": f"S3 channel delay {delay} ms, loss {loss}",
                "baseline": "paper",
                "env_kwargs": {"duration": duration, "delay_ms": delay, "packet_loss": loss},
                "reset_options": {},
                "seeds": [0] if quick else [0, 1],
                "paper": {"qualitative": "not in the thesis (no channel delay simulated)"},
            }
        )
    hardware_seeds = [0] if quick else [0, 1, 2]
    cases.append(
        {
            "scenario": "S3 teleoperation, hardware",
            "baseline": "paper",
            "env_kwargs": {"duration": duration},
            "reset_options": {},
            "seeds": hardware_seeds,
            "conditions": "hardware",
            "paper": dict(HARDWARE_BARS),
        }
    )
    cases.append(
        {
            "scenario": "S3 operator='agent', hardware, human model (4.8) as the operator policy",
            "baseline": "human_operator",
            "env_kwargs": {"duration": duration, "operator": "agent"},
            "reset_options": {},
            "seeds": [0],
            "conditions": "hardware",
            "paper": dict(HARDWARE_BARS),
        }
    )
    return cases


def robustness_cases() -> list[dict]:
    """The "paper" baseline on the first 2 s of S3 (the contact transient and the start of the
    x motion; about 3 s of CPU per episode), for the evaluation's sweep of the conditions
    (force_noise; the table has no friction) on the ideal profile."""
    return [
        {
            "scenario": "S3 teleoperation, first 2 s",
            "baseline": "paper",
            "env_kwargs": {"duration": 2.0},
            "reset_options": {},
            "seeds": [0],
            "metric": "slave_cart_err_max_mm",
            "metric_label": "slave Cartesian error (mm)",
        }
    ]


# the module docstring (Gymnasium's sections) is the env's manual, with its conditions table
__doc__ = __doc__.replace("<conditions table>", condition_table_md(CONDITIONS))
TeleoperationEnv.__doc__ = __doc__
