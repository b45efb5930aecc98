"""CooperativeGrasp-v0: two arms squeeze an object between their pads and carry it (paper 000).

## Description
Paper 000 (Arteaga, Gudino-Lau & Maya-Ortiz 2007): a CRS A465 and a CRS A255 (joints 1-3 each,
spatial RRR) hold a box 0.31 m wide between their end-effector pads and carry it around a vertical
circle while squeezing it with a prescribed normal force, without measuring joint velocities. Each
arm is constrained to the plane of its face of the object: phi_1 = b_1 - x_1, phi_2 = x_2 - b_2
(compression positive, docs/papers.md A6), b_1 = 0.626 m, b_2 = 0.936 m, where x_i is the x
coordinate of the pad's contact point. The box is a real PyBullet rigid body (mass, friction)
held only by friction at the two pads: it can slip and fall, which ends the episode.

Schedule (paper 000 section 3, docs/papers.md A8-A10; ``schedule="full"``, times x
``time_scale``):

| time (s) | motion | mode |
|---|---|---|
| 0-8, 8-10 | quintic from 4 cm off the faces to the grasp pose (b_i, 0, z_g), hold | free |
| 10-15 | press, stationary; f_d = 1.5 (t - 10) | constrained |
| 15-20 | carry up to the circle start (b_i, 0, 0.585) (quintic) | constrained |
| 20-60 | circle in y-z (r 0.05, centre (0, 0.535)), theta = 2 pi quintic((t-20)/40) | constrained |
| 60-65 | put the box back on the table (quintic); f_d = 15 - 1.5 (t - 60) | constrained |
| 65-70 | stationary, force to zero | constrained |
| 70-78, 78-80 | release and return to the start pose, hold | free |

During the circle f_d = 15 + 5 sin(6 pi (t - 20)/80) N.

``schedule="circle"`` (for RL, shorter): the box starts held in a fixture at the circle start
(a rail that leaves it free along x, so the two squeezes balance through it as when it is carried),
between pads already touching it; f_d ramps 0 -> 15 N over 0-2 s while the fixture holds it, the
fixture is removed at 2 s and the circle runs (40 s x ``time_scale``), with f_d as in 20-60 s of
the full schedule; the 2 s pre-roll is not scaled.

## Action Space
``Box(-1, 1, (6,), float32)``: joint torques of the A465 (joints 1-3) then the A255, normalised
by the torque limits (150, 200, 100) and (60, 80, 40) N m. Out-of-range actions are clipped.

## Observation Space
``Dict`` of float64 Boxes:

| key | shape | unit | meaning |
|---|---|---|---|
| ``q`` | (6,) | rad | joint positions, A465 then A255 (quantised by ``encoder_resolution`` > 0) |
| ``force`` | (2,) | N | normal (x) force of each pad, compression positive, noisy |
| ``force_xyz`` | (6,) | N | full contact force on each pad, world frame, noisy |
| ``x_ref`` | (6,) | m | desired pad contact points |
| ``dx_ref`` | (6,) | m/s | their velocities |
| ``ddx_ref`` | (6,) | m/s^2 | their accelerations |
| ``force_ref`` | (2,) | N | desired normal force of each arm |
| ``constrained`` | (1,) | | 1 between grasp and release (the constraint holds), else 0 |
| ``time`` | (1,) | s | simulated time |
| ``dq`` | (6,) | rad/s | joint velocities, **only** with ``velocity_observed=True`` |

## Rewards
The sum of the terms in ``info["reward_terms"]``, per step:

- ``position``: -``position_weight`` (||e_1|| + ||e_2||), the Cartesian pad errors e_i (m;
  default weight 100 per m, i.e. -1 per 10 mm);
- ``force`` (constrained phase only): -``force_weight`` (|dlam_1| + |dlam_2|), the errors of the
  true contact force (N; default 0.2 per N, i.e. -1 per 5 N);
- ``drop`` (alone) when the object is dropped: -``drop_weight`` (default 100); ``unstable``
  (alone, -100) when the simulation is unstable.

## Starting State
Both arms at rest at the start pose (full: pads 4 cm off the faces at z_g; circle: pads on the
faces at the circle start, touching them) plus a seeded uniform offset of the start point of
+-``start_noise`` m per axis (default 0.001; along the faces only in the circle schedule).
The box rests on a table (full) or in the fixture (circle).

## Episode End
Truncated when the schedule ends (success if the box was never dropped); terminated when the box is
dropped (``info["dropped"] = True``: the box centre is more than 3 cm away from the midpoint of the
pads while grasped, or fell off the table), or when the physics is unstable (``info["unstable"]``:
non-finite state, penetration, or a pad force above ``max_contact_force``, twice the largest tip
force either arm's torque limits hold at its start pose, about 2 kN;
``episode_metrics["implausible_force"]``).
``info["episode_metrics"]``: ``cart_err_rms_mm``, ``cart_err_max_mm`` (both arms, constrained
phase), ``cart_err_rms_circle_mm``, ``force_err_rms_N``/``force_err_max_N`` (worst arm, during the
circle; per arm with suffix ``_1``/``_2``), ``observer_err_max_deg`` / ``observer_err_rms_deg`` (|q
- q^| over the circle, reported by the controller; NaN for a policy that reports none),
``velocity_err_rms`` (rad/s), ``joint_err_max_deg``, ``dropped``, ``unstable``, ``success``,
``completed``. Registered with ``max_episode_steps=8889`` (the full 80 s schedule at 9 ms);
``time_scale`` > 1 or a shorter control period needs ``gymnasium.make(..., max_episode_steps=N)``
with N the episode's length (or -1: no TimeLimit), else ``reset`` raises ``ValueError``; a
``TimeLimit`` cut (``gymnasium.make(..., max_episode_steps=n)``) gets ``info["episode_metrics"]`` of
the episode so far. ``episode_log``: the ``log_columns``, ``q_ref`` (the IK of ``x_ref``) and the
controller's diagnostics ``t_diag``, ``diag_z``, ``diag_dq_o``, ``diag_dq``.

## Arguments
``gymnasium.make("contactgym/CooperativeGrasp-v0", schedule="full", time_scale=1.0,
velocity_observed=False, shared_sensor=False, z_grasp=0.485, position_weight=100.0,
force_weight=0.2, drop_weight=100.0, conditions="ideal", randomize=False, encoder_resolution=None,
force_noise=None, force_bias=None, box_mass=None, friction=None, physics=None,
render_mode=None)`` (``params``: ranges and units).
``shared_sensor=True`` tells the controllers (``controller_context().shared_sensor``) to use the
A465's sensor for both arms, as in the paper's experiment; the observation still carries both
sensors. ``reset(options=...)`` accepts each condition (that episode's value, e.g. ``box_mass``
in kg, ``friction`` the pad-box Coulomb coefficient), ``randomize`` and ``start_noise`` (m).

### Conditions
``conditions="ideal"`` (default) is v0 exactly: a 0.1 N force sensor, exact encoders, a 0.3 kg
box, pad friction 0.8. ``conditions="hardware"`` (``contactgym/CooperativeGraspHardware-v0``)
is paper 000's experiment as far as it can be sourced: counting encoders, a noisier sensor with
an offset, and a box whose mass and pad friction are drawn per episode. A condition given as an
argument (None: the profile's value) or reset option overrides it; ``randomize=True`` draws each
condition with a randomize range from it. The baselines see only ``nominal_conditions`` (a
range's middle), never the drawn values. No ``velocity`` condition: the robot measures no joint
velocities (paper 000's premise; ``velocity_observed=True`` gives the exact ones), the
baselines estimate them. docs/conditions/cooperative_grasp.md has the reasoning behind each
value.

{conditions}

## Physics
Rigid contacts (Bullet defaults), physics dt = 1 ms, 9 substeps per control period T_s = 9 ms
(torques held), 10 solver iterations, gravity -9.81 z, restitution 0. Pads: spheres of 2 cm radius
(rounded rubber fingertips, lateral friction 1, spinning friction 0.05, compliant contact
K = 5e4 N/m, B = 1000 N s/m), box 0.31 x 0.08 x 0.08 m, ``box_mass`` (0.3 kg), lateral friction
``friction`` (the pair's coefficient is the product, so ``friction``), spinning friction 0.05;
table friction 0.5. Arms: docs/papers.md A11's placeholders with the reflected motor inertia lumped
into the link inertias (``contactgym.models.arms``). The force sensor is the contact force between
pad and box averaged over the 9 physics steps of the control period (an ideal anti-aliasing filter;
``force`` is its normal component), plus an offset drawn per episode (std ``force_bias`` per axis)
and Gaussian noise (std ``force_noise``) on each of the 6 axes (``contactgym.sim.ForceNoise``);
``q`` is quantised to counts of ``encoder_resolution`` (``contactgym.sim.quantise``).

## Rendering
Both arms, the box and its table from the front (``camera``). ``playback_speed = 2.0``: twice
real time, in the GUI and in videos (``render_mode="rgb_array_list"``, 30 fps): a frame every
67 ms of simulated time, about every 7th control step (9 ms); the 80 s schedule plays in 40 s.

## Version History
* v0: first version.
* Same id, on the declarative env skeleton: every evaluation figure bitwise unchanged; unknown
  arguments raise ``ValueError`` (was ``TypeError``); reward weights are arguments with the old
  constants as defaults and ``info["reward_terms"]`` holds the terms: params
  ``position_weight``/``force_weight``/``drop_weight`` (multiplying where the old code divided:
  rewards may differ in the last bit); a drop at the very last step is now also ``truncated``.
* Same id, with conditions (ideal profile: every evaluation figure bitwise unchanged): the
  arguments ``force_noise``, ``encoder_resolution``, ``box_mass`` and ``friction`` and the reset
  options ``box_mass`` and ``friction`` are conditions (same names and meaning, default None:
  the profile's value, the ideal one being v0's default); ``friction`` accepts 0 (frictionless
  pads: the box slides out) and ``force_noise`` up to 100 N (the catalogue's range, was 10);
  new ``force_bias`` (sensor offset per episode), ``conditions`` (``"hardware"``:
  ``CooperativeGraspHardware-v0``) and ``randomize``.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass
from operator import add, mul, sub
from typing import NamedTuple

import numpy as np

from ..models.arms import PAD_RADIUS, AnthropomorphicModel, spatial_a255_spec, spatial_a465_spec
from ..models.small import dot3
from ..models.trajectories import cooperative_force, quintic, quintic_segment
from ..sim import (
    ForceNoise,
    PadForceWindow,
    PhysicsSettings,
    Robot,
    add_box,
    add_rail_fixture,
    quantise,
)
from .base import ContactEnv, torque_action_space
from .conditions import Condition, Range, condition_table_md
from .schema import Column, ControllerContext, EpisodeLog, Field, Param

B1, B2 = 0.626, 0.936  # constraint planes [37] (m)
A255_BASE, A255_YAW = (1.25, 0.0, 0.0), np.pi
BOX_SIZE = (0.31, 0.08, 0.08)
Z_TOP, RADIUS = 0.585, 0.05  # circle start (top) and radius [38]-[39]
START_OFFSET = 0.04  # initial pads 4 cm off the faces (docs/papers.md A10)
DROP_DISTANCE = 0.03
START_NOISE = 0.001  # default half-width of the start point's uniform offset (m)
PREROLL = 2.0  # circle schedule: the fixture holds the box while f_d ramps to 15 N (s)
# Compliant rubber pads: the stiffness of docs/papers.md AN5 (5e4 N/m), damping raised from its
# 50 to 1000 N s/m (damping ratio ~0.6 against the arms' effective mass): with 50 the pad-object
# contact mode (~55 rad/s) is far above what the velocity observer sees at T_s = 9 ms and the
# A255 bounced on the object.
PAD_STIFFNESS, PAD_DAMPING = 5e4, 1000.0

#: one encoder count of joints 1-3 of both arms (rad): 1000-line quadrature motor encoders (4000
#: counts per motor turn) behind the 100:1 gearing of the A465 (thesis 001 Table B.3)
ENCODER_RESOLUTION = 2.0 * math.pi / (4000 * 100)

#: the conditions (``contactgym.envs.conditions``); the ideal profile is v0's defaults exactly
CONDITIONS = (
    Condition(
        "encoder_resolution",
        0.0,
        ENCODER_RESOLUTION,
        source="assumption: 4000 counts per motor turn behind the 100:1 gears of thesis 001 "
        "Table B.3 (1.57e-5 rad), both arms",
    ),
    Condition(
        "force_noise",
        0.1,
        0.5,
        Range(0.0, 1.0),
        source="assumption: the low end of the 0.5-1 N of this lab's A465 F/T sensor "
        "(docs/papers.md T26); paper 000 Fig. 4 shows F_x 'with some noise'",
    ),
    Condition(
        "force_bias",
        0.0,
        1.0,
        Range(0.0, 2.0),
        source="assumption: an F/T offset of about 1 N per axis, not tared (the baselines "
        "tare the sensors in free motion)",
    ),
    Condition(
        "box_mass",
        0.3,
        Range(0.2, 0.4),
        Range(0.1, 0.8),
        source="assumption: paper 000 gives no mass; 0.2-0.4 kg around the 0.3 kg of our "
        "object model (docs/papers.md AN5)",
        param=Param("box_mass", 0.3, low=0.0, high=5.0, open_low=True, unit="kg", doc="box mass"),
    ),
    Condition(
        "friction",
        0.8,
        Range(0.6, 1.0),
        Range(0.5, 1.2),
        source="assumption: rubber pads on a cardboard box, mu 0.6-1.0 around the ideal 0.8",
    ),
)


class GraspSchedule:
    """References of paper 000's experiment for both pads: (x_d, dx_d, ddx_d) (6,) each,
    f_d (2,), constrained flag. ``kind`` "full" (80 s) or "circle" (42 s); times x ``scale``."""

    def __init__(self, kind: str = "full", scale: float = 1.0, z_grasp: float = 0.485):
        self.kind = kind
        self.scale = float(scale)
        self.z_g = float(z_grasp)
        self.grasp = [np.array([B1, 0.0, self.z_g]), np.array([B2, 0.0, self.z_g])]
        self.top = [np.array([B1, 0.0, Z_TOP]), np.array([B2, 0.0, Z_TOP])]
        self.start = [self.grasp[0] - [START_OFFSET, 0, 0], self.grasp[1] + [START_OFFSET, 0, 0]]
        self._grasp_f, self._top_f, self._start_f = (
            [tuple(float(v) for v in p) for p in pts] for pts in (self.grasp, self.top, self.start)
        )
        if kind == "full":
            self.duration, self.circle = 80.0 * self.scale, (20.0 * self.scale, 60.0 * self.scale)
            self.lift_time = 15.0 * self.scale
        else:  # the fixture pre-roll is not scaled (the force loop needs ~2 s to settle)
            self.duration = PREROLL + 40.0 * self.scale
            self.circle = (PREROLL, self.duration)
            self.lift_time = PREROLL

    def _u(self, t):
        """Paper time (s) of env time t: the 80 s schedule, or the circle's 20-60 s."""
        if self.kind == "full":
            return t / self.scale
        return 20.0 + max(0.0, t - PREROLL) / self.scale

    def is_constrained(self, t, u=None) -> bool:
        """Between grasp and release (``u``: the paper time of t, where the caller has it)."""
        return self.kind == "circle" or 10.0 <= (self._u(t) if u is None else u) < 70.0

    def force(self, t, u=None) -> float:
        """f_d at t (``u``: the paper time of t, where the caller has it)."""
        if self.kind == "circle" and t < PREROLL:
            return 15.0 * t / PREROLL
        return cooperative_force(self._u(t) if u is None else u)[0]

    def _circle(self, u, t0):
        """(y, z) of the circle and their derivatives, plain floats (6,)."""
        s, ds, dds = quintic(u - t0, 0.0, 40.0)
        th, dth, ddth = 2 * math.pi * s, 2 * math.pi * ds, 2 * math.pi * dds
        sin, cos = math.sin(th), math.cos(th)
        y, z = RADIUS * sin, Z_TOP - RADIUS + RADIUS * cos
        dy, dz = RADIUS * cos * dth, -RADIUS * sin * dth
        ddy = -RADIUS * sin * dth**2 + RADIUS * cos * ddth
        ddz = -RADIUS * cos * dth**2 - RADIUS * sin * ddth
        return y, z, dy, dz, ddy, ddz

    def _arm(self, i, u, circle):
        """Pad i's (x, dx/du, d2x/du2) at paper time u, lists of floats; ``circle`` gives the
        (y, z) part shared by both pads during the circle."""
        g, top, st = self._grasp_f[i], self._top_f[i], self._start_f[i]
        if u < 10.0:
            return quintic_segment(u, 0.0, 8.0, st, g)
        if u < 15.0:
            return list(g), [0.0] * 3, [0.0] * 3
        if u < 20.0:
            return quintic_segment(u, 15.0, 20.0, g, top)
        if u < 60.0:
            y, z, dy, dz, ddy, ddz = circle
            return [g[0], y, z], [0.0, dy, dz], [0.0, ddy, ddz]
        if u < 70.0:
            return quintic_segment(u, 60.0, 65.0, top, g)
        return quintic_segment(u, 70.0, 78.0, g, st)

    def floats(self, t):
        """:meth:`__call__` as lists of floats: x, dx, ddx (6 each), f_d (float), constrained."""
        u = self._u(t)
        circle = self._circle(u, 20.0) if 20.0 <= u < 60.0 else None
        (x1, dx1, ddx1), (x2, dx2, ddx2) = self._arm(0, u, circle), self._arm(1, u, circle)
        sc, sc2 = self.scale, self.scale**2
        dx = [v / sc for v in dx1 + dx2]
        ddx = [v / sc2 for v in ddx1 + ddx2]
        return x1 + x2, dx, ddx, self.force(t, u), self.is_constrained(t, u)

    def __call__(self, t):
        x, dx, ddx, f, constrained = self.floats(t)
        return np.array(x), np.array(dx), np.array(ddx), np.array([f, f]), constrained


@dataclass(frozen=True)
class ArmContext:
    """What a baseline knows of one arm."""

    #: the arm's kinematic and dynamic model (its base placed in the world)
    model: AnthropomorphicModel
    #: +1 for phi = x - b, -1 for phi = b - x (docs/papers.md A6: compression positive)
    sign: float
    #: b (m), the constraint plane x = b of the pad's contact point
    plane: float
    #: world vector from the tip-link origin to the pad's contact point (m), (3,)
    pad_offset: np.ndarray
    #: joint positions at reset (rad), (3,): the start pose the arm is homed to (the true one;
    #: with ``encoder_resolution`` the first reading differs from it by under half a count)
    q0: np.ndarray


@dataclass(frozen=True)
class CooperativeGraspContext(ControllerContext):
    """What a baseline may know of CooperativeGrasp-v0: never the episode's box mass, friction
    or sensor offset, only the nominal conditions (``conditions``: a range's middle)."""

    #: the A465, then the A255
    arms: tuple[ArmContext, ArmContext]
    #: True: both controllers use the A465's force sensor (the paper's experiment, A7)
    shared_sensor: bool
    #: write-only channel for a controller's internal signals, ``diagnostics(z=, dq_o=)``: the
    #: observer error z (6,) or None without an observer, the velocity estimate (6,); the env
    #: logs them (``episode_log["diag_z"]``, ...) for Fig. 5 and returns nothing
    diagnostics: Callable[..., None]


class PadContact(NamedTuple):
    """The grasp's contact as the base reports it: in contact when either pad is; the A465 pad's
    normal force; the deepest penetration of the control period's physics steps."""

    in_contact: bool
    normal_force: float
    penetration: float


#: the observer error logged for a controller without an observer
_NO_Z = (math.nan,) * 6

#: the controller's diagnostics, one row per call (``_record_diagnostics``)
DIAGNOSTIC_COLUMNS = (
    Column("t", (), "s", "time of the observation the controller acted on"),
    Column("z", (6,), "rad", "observer error z = q - q^ (NaN without an observer)"),
    Column("dq_o", (6,), "rad/s", "the controller's velocity estimate"),
    Column("dq", (6,), "rad/s", "the true joint velocities of that observation"),
)


class CooperativeGraspEnv(ContactEnv):
    __doc__ = __doc__

    physics = PhysicsSettings(dt=1e-3, steps_per_control=9, solver_iterations=10)
    action_floats = True  # the laws run on floats: _apply_action takes the action's floats
    baselines = {
        "observer": "contactgym.controllers.cooperative_observer:make_observer",
        "numdiff": "contactgym.controllers.cooperative_observer:make_numdiff",
    }
    max_penetration = 0.01
    camera = {"eye": (0.78, -1.4, 0.9), "target": (0.78, 0.0, 0.45), "up": (0.0, 0.0, 1.0)}
    playback_speed = 2.0
    params = (
        Param("schedule", "full", kind="str", choices=("full", "circle"), doc="the schedule"),
        Param("time_scale", 1.0, low=0.0, high=10.0, open_low=True, doc="schedule time factor"),
        Param("velocity_observed", False, kind="bool", doc="observe dq (the paper does not)"),
        Param("shared_sensor", False, kind="bool", doc="the A465's sensor for both controllers"),
        Param("z_grasp", 0.485, low=0.45, high=0.55, unit="m", doc="grasp height z_g (A10)"),
        Param("position_weight", 100.0, low=0.0, unit="1/m", doc="weight of the pad errors"),
        Param("force_weight", 0.2, low=0.0, unit="1/N", doc="weight of the force errors"),
        Param("drop_weight", 100.0, low=0.0, doc="penalty for dropping the box"),
    )
    condition_table = CONDITIONS
    reset_options = (
        Param("start_noise", START_NOISE, low=0.0, high=0.01, unit="m", doc="start offset"),
    )
    observation_fields = (
        Field("q", 6, "rad", "joint positions, A465 then A255 (quantised: encoder_resolution)"),
        Field("force", 2, "N", "normal (x) force of each pad, compression positive, noisy"),
        Field("force_xyz", 6, "N", "contact force on each pad, world frame, noisy"),
        Field("x_ref", 6, "m", "desired pad contact points"),
        Field("dx_ref", 6, "m/s", "their velocities"),
        Field("ddx_ref", 6, "m/s^2", "their accelerations"),
        Field("force_ref", 2, "N", "desired normal force of each arm"),
        Field("constrained", 1, "", "1 between grasp and release, else 0", low=0.0, high=1.0),
        Field("time", 1, "s", "simulated time", low=0.0),
    )
    #: the extra field of ``velocity_observed=True``
    velocity_field = Field("dq", 6, "rad/s", "joint velocities (velocity_observed=True only)")
    log_columns = (
        Column("t", (), "s", "time"),
        Column("q", (6,), "rad", "true joint positions"),
        Column("dq", (6,), "rad/s", "true joint velocities"),
        Column("x", (6,), "m", "pad contact points"),
        Column("x_ref", (6,), "m", "desired pad contact points"),
        Column("force", (2,), "N", "observed normal forces (noisy)"),
        Column("force_true", (2,), "N", "true normal forces (period means)"),
        Column("force_xyz", (6,), "N", "observed pad forces (noisy)"),
        Column("force_ref", (2,), "N", "desired normal forces"),
        Column("tau", (6,), "N m", "applied joint torques"),
        Column("box", (3,), "m", "box centre"),
        Column("constrained", (), "", "constrained phase", dtype=bool),
    )

    def _setup(self):
        p = self.params
        self.schedule_kind, self.time_scale = p.schedule, p.time_scale
        self.velocity_observed, self.shared_sensor = p.velocity_observed, p.shared_sensor
        self.z_grasp = p.z_grasp
        self.schedule = GraspSchedule(p.schedule, p.time_scale, p.z_grasp)
        self.models = [
            AnthropomorphicModel(spatial_a465_spec("pad")),
            AnthropomorphicModel(spatial_a255_spec("pad"), base_xyz=A255_BASE, base_yaw=A255_YAW),
        ]
        self.signs = (-1.0, 1.0)  # phi_1 = b_1 - x_1, phi_2 = x_2 - b_2 (docs/papers.md A6)
        self.planes = (B1, B2)
        # pad contact point = tip centre + offset (the pads face each other along x)
        self.offsets = [np.array([PAD_RADIUS, 0, 0]), np.array([-PAD_RADIUS, 0, 0])]
        self._offsets6 = np.concatenate(self.offsets)
        self._offsets_f = tuple(self._offsets6.tolist())  # the floats _pads adds
        self.limits = np.concatenate([m.torque_limit for m in self.models])
        self._limits = self.limits.tolist()
        self.action_space = torque_action_space(6)
        if p.velocity_observed:
            self.observation_fields = (*self.observation_fields, self.velocity_field)
        self.diagnostics_log = EpisodeLog(DIAGNOSTIC_COLUMNS)

    def episode_duration(self) -> float:
        """The schedule's length (80 s or 2 s + 40 s, times ``time_scale``)."""
        return self.schedule.duration

    # ------------------------------------------------------------------ build
    def _build(self, options):
        w, c = self.world, self.conditions
        self.box_mass, self.friction = c.box_mass, c.friction
        start_noise = options.get("start_noise", START_NOISE)
        sch = self.schedule
        x0, *_ = sch(0.0)
        noise = self.np_random.uniform(-start_noise, start_noise, 6)
        if sch.kind == "circle":  # pads exactly on the faces: perturb along the faces only
            noise[[0, 3]] = 0.0
        x0 = x0 + noise
        self.robots = []
        tip_forces = []
        for i, (name, base, yaw) in enumerate(
            (("a465_spatial_pad", (0, 0, 0), 0.0), ("a255_spatial_pad", A255_BASE, A255_YAW))
        ):
            q0 = self.models[i].ik(x0[3 * i : 3 * i + 3] - self.offsets[i])
            tip_forces.append(self.models[i].max_tip_force(q0))
            robot = Robot(w, name, base, yaw, q0=q0, tip_friction=1.0)
            robot.set_dynamics(
                spinningFriction=0.05,
                contactStiffness=PAD_STIFFNESS,
                contactDamping=PAD_DAMPING,
            )
            self.robots.append(robot)
        self.max_contact_force = self.FORCE_BOUND_FACTOR * max(tip_forces)
        half = [s / 2 for s in BOX_SIZE]
        z_box = self.z_grasp if sch.kind == "full" else Z_TOP
        centre = [(B1 + B2) / 2, 0.0, z_box]
        self.box = add_box(
            w,
            half,
            centre,
            mass=self.box_mass,
            rgba=(0.2, 0.6, 0.3, 1),
            lateralFriction=self.friction,
            spinningFriction=0.05,
            restitution=0.0,
            linearDamping=0.0,
            angularDamping=0.0,
        )
        self.table = None
        self.fixture = None
        if sch.kind == "full":
            top = self.z_grasp - BOX_SIZE[2] / 2
            self.table = add_box(
                w,
                [0.08, 0.12, top / 2],
                [(B1 + B2) / 2, 0.0, top / 2],
                rgba=(0.5, 0.4, 0.3, 1),
                lateralFriction=0.5,
                restitution=0.0,
            )
            self.table_top = top
        else:
            self.fixture = add_rail_fixture(w, self.box, centre, axis=(1.0, 0.0, 0.0))
            self.table_top = None
        # the fixture goes before the control step that reaches lift_time (circle schedule)
        self._lift_step = self._steps_to(sch.lift_time)
        # without the table, one query for the whole scene is cheaper than one per pad
        self.pad_forces = PadForceWindow(
            w,
            [(r.body, r.tip_link) for r in self.robots],
            self.box,
            whole_scene_query=self.table is None,
        )
        w.add_pre_step(self.pad_forces.pre_step)
        # the pad sensors: white noise per sample and an offset per episode, both per axis
        self.force_sensor = ForceNoise(sigma=c.force_noise, bias_std=c.force_bias)
        self.q0 = np.array(self._state()[0])
        self._dropped = False
        if c.force_noise > 0:  # unused, but it keeps v0's seeded noise sequence
            self.np_random.normal(0.0, c.force_noise, 6)
        self._force_bias = self.force_sensor.draw_bias(self.np_random, 6)  # ideal: no draw
        self.diagnostics_log.clear()
        self._q_ref_cache = None

    # ------------------------------------------------------------------ step
    def _apply_action(self, a):
        self._tau = tau = list(map(mul, a, self._limits))  # a * limits, floats
        self.robots[0].set_torques(tau[:3])
        self.robots[1].set_torques(tau[3:])
        if self.fixture is not None and self._steps + 1 >= self._lift_step:
            self.world.remove_constraint(self.fixture)  # the box is free from this step on
            self.fixture = None

    def _state(self):
        """Joint positions and velocities of both arms, 6 floats each (lists): one query per
        arm."""
        (q1, dq1), (q2, dq2) = (r.state_lists() for r in self.robots)
        return q1 + q2, dq1 + dq2

    def _pads(self, q):
        """Pad contact points, fk(q_i) + offset_i (6 floats, a list), of the joint positions q
        (6 floats): the models' closed-form kinematics on floats."""
        (m0, m1), o = self.models, self._offsets_f
        p = m0.kinematics(q[:3], jacobian=False) + m1.kinematics(q[3:], jacobian=False)
        return list(map(add, p, o))

    def _observe(self):
        q, dq = self._state()
        self._q_true, self._dq_true = q, dq
        pads = self.pad_forces.read()  # the mean over the period (after a reset: the current)
        f_xyz, readings = pads.force, pads.readings
        self.contact_reading = PadContact(
            readings[0].in_contact or readings[1].in_contact,
            max(0.0, readings[0].normal_force),
            pads.penetration,
        )
        self._lam_true = [-f_xyz[0], f_xyz[3]]  # normal (x) components, compression +
        f_noisy = self.force_sensor.apply(f_xyz, self._force_bias, self.np_random).tolist()
        t = self.world.time
        x_d, dx_d, ddx_d, f_d, constrained = self.schedule.floats(t)
        f_d = float(f_d)
        self._refs = (x_d, f_d, constrained)  # what _after_step and the reward read
        obs = {
            "q": quantise(q, self.conditions.encoder_resolution),
            "force": [-f_noisy[0], f_noisy[3]],
            "force_xyz": f_noisy,
            "x_ref": x_d,
            "dx_ref": dx_d,
            "ddx_ref": ddx_d,
            "force_ref": [f_d, f_d],
            "constrained": 1.0 if constrained else 0.0,
            "time": t,
        }
        if self.velocity_observed:
            obs["dq"] = dq
        return obs

    def _check_drop(self, x, constrained):
        box = self._box = self.world.base_position(self.box)  # (x, y, z) of the box centre
        if constrained and self.fixture is None:
            x1, y1, z1, x2, y2, z2 = x  # distance (y, z) to the pads' midpoint
            if math.hypot(box[1] - 0.5 * (y1 + y2), box[2] - 0.5 * (z1 + z2)) > DROP_DISTANCE:
                return True
        floor = self.table_top if self.table_top is not None else Z_TOP - 0.2
        return box[2] - BOX_SIZE[2] / 2 < floor - 0.02

    def _after_step(self, obs):
        q = self._q_true
        self._x = x = self._pads(q)
        constrained = self._refs[2]
        self._dropped = self._dropped or self._check_drop(x, constrained)
        self.log.append(
            t=self.world.time,
            q=q,
            dq=self._dq_true,
            x=x,
            x_ref=obs["x_ref"],
            force=obs["force"],
            force_true=self._lam_true,
            force_xyz=obs["force_xyz"],
            force_ref=obs["force_ref"],
            tau=self._tau,
            box=self._box,
            constrained=constrained,
        )

    def _record_diagnostics(self, z, dq_o):
        """The ``diagnostics`` channel of the controller context: a controller's observer error
        z (None without an observer) and velocity estimate, logged with the true velocities of
        the state the observation was taken in."""
        if self.world is None:
            return
        self.diagnostics_log.append(
            t=self.world.time,
            z=_NO_Z if z is None else list(z),  # copies
            dq_o=list(dq_o),
            dq=self._dq_true,
        )

    def _reward_terms(self, obs):
        p = self.params
        if self._dropped:
            return {"drop": -p.drop_weight}
        x_d, f_d, constrained = self._refs
        e = list(map(sub, self._x, x_d))  # the pad errors e_1 = e[:3], e_2 = e[3:]
        # ||e_1|| + ||e_2||, each the root of its sum of squares (the value of np.linalg.norm)
        e1, e2 = e[:3], e[3:]
        err = math.sqrt(dot3(e1, e1)) + math.sqrt(dot3(e2, e2))
        terms = {"position": -p.position_weight * err}
        if constrained:
            lam = self._lam_true
            terms["force"] = -p.force_weight * (abs(lam[0] - f_d) + abs(lam[1] - f_d))
        return terms

    def _terminated(self):
        return self._dropped  # the box fell (the end of the schedule is the base's truncation)

    def step(self, action):
        obs, reward, terminated, truncated, info = super().step(action)
        info["dropped"] = bool(self._dropped)
        return obs, reward, terminated, truncated, info

    def _completed(self) -> bool:
        """The schedule ran to its end: a logged row for each of the episode's steps."""
        return len(self.log) >= self._episode_steps

    def _is_success(self):
        return (not self._dropped) and self._completed()

    def controller_context(self):
        arms = tuple(
            ArmContext(
                model=self.models[i],
                sign=self.signs[i],
                plane=self.planes[i],
                pad_offset=self.offsets[i].copy(),
                q0=self.q0[3 * i : 3 * i + 3].copy(),
            )
            for i in range(2)
        )
        return CooperativeGraspContext(
            dt=self.settings.control_dt,
            torque_limit=self.limits.copy(),
            arms=arms,
            shared_sensor=self.shared_sensor,
            diagnostics=self._record_diagnostics,
            conditions=self.nominal_conditions,
        )

    # --------------------------------------------------------------- metrics
    def _derived_log(self, arrays):
        """Adds ``q_ref`` (the IK of ``x_ref``, the joint reference of Fig. 2) and the
        controller's diagnostics: ``t_diag``, ``diag_z``, ``diag_dq_o``, ``diag_dq``."""
        arrays["q_ref"] = self._joint_references(arrays["x_ref"])
        for name, values in self.diagnostics_log.arrays().items():
            arrays["t_diag" if name == "t" else "diag_" + name] = values
        return arrays

    def _joint_references(self, x_ref):
        """IK of each row of the pad references (N, 6) -> (N, 6); a row equal to the one before
        (the references hold still) reuses its result, and the last table is kept."""
        cache = self._q_ref_cache
        if cache is not None and cache[0] is self.log.rows and len(cache[1]) == len(x_ref):
            return cache[1]
        m0, m1 = self.models
        out, last, q_ref = np.empty_like(x_ref), None, None
        for n, row in enumerate(x_ref):
            x = row.tolist()
            if x != last:
                pads = row - self._offsets6
                q_ref = m0.ik(pads[:3]).tolist() + m1.ik(pads[3:]).tolist()
                last = x
            out[n] = q_ref
        self._q_ref_cache = (self.log.rows, out)
        return out

    def _episode_metrics(self, unstable):
        log = self.episode_log
        t = log["t"]
        nan = float("nan")
        m = {"unstable": bool(unstable), "dropped": bool(self._dropped)}
        m["completed"] = self._completed()
        m["success"] = bool(m["completed"] and not self._dropped and not unstable)
        if len(t) == 0:
            return m
        e = log["x"] - log["x_ref"]
        err = np.stack([np.linalg.norm(e[:, :3], axis=1), np.linalg.norm(e[:, 3:], axis=1)], 1)
        err_mm = 1000.0 * err
        con = log["constrained"]
        c0, c1 = self.schedule.circle
        circ = (t > c0 + 1e-9) & (t <= c1 + 1e-9)

        def rms(x):
            return float(np.sqrt(np.mean(x**2))) if x.size else nan

        def mx(x):
            return float(np.max(np.abs(x))) if x.size else nan

        m["cart_err_rms_mm"] = rms(err_mm[con])
        m["cart_err_max_mm"] = mx(err_mm[con])
        m["cart_err_rms_circle_mm"] = rms(err_mm[circ])
        m["cart_err_max_circle_mm"] = mx(err_mm[circ])
        df = log["force_true"] - log["force_ref"]
        for i in range(2):
            m[f"force_err_rms_N_{i + 1}"] = rms(df[circ, i])
            m[f"force_err_max_N_{i + 1}"] = mx(df[circ, i])
        m["force_err_rms_N"] = max(m["force_err_rms_N_1"], m["force_err_rms_N_2"])
        m["force_err_max_N"] = max(m["force_err_max_N_1"], m["force_err_max_N_2"])
        m["joint_err_max_deg"] = float(np.degrees(mx(log["q"][circ] - log["q_ref"][circ])))
        td = log["t_diag"]
        if td.size:
            dcirc = (td > c0 + 1e-9) & (td <= c1 + 1e-9)
            z = np.degrees(log["diag_z"][dcirc])
            has_z = z.size and np.all(np.isfinite(z))
            m["observer_err_max_deg"] = mx(z) if has_z else nan
            m["observer_err_rms_deg"] = rms(z) if has_z else nan
            m["velocity_err_rms"] = rms(log["diag_dq_o"][dcirc] - log["diag_dq"][dcirc])
        else:
            m["observer_err_max_deg"] = m["observer_err_rms_deg"] = m["velocity_err_rms"] = nan
        return m


def evaluation_cases(quick: bool = False) -> list[dict]:
    """Paper 000's experiment (full 80 s schedule, 5 seeds) for both baselines, under the ideal
    conditions and then under the hardware ones (``"conditions": "hardware"``: run on
    CooperativeGraspHardware-v0); quick: a short time-scaled circle (ideal) and the full
    schedule at a quarter of its time (hardware: it starts in free motion, where the baselines
    tare the sensors), one seed each. The paper reports no numbers (paper 000, Figs. 2-6): its
    qualitative claims are given as strings. No case starts from a pre-load: the full schedule
    starts 4 cm off the box, the circle with the squeeze ramping up from 0 N."""
    paper = {
        "cart_err_rms_mm": "small; larger in constrained motion (Fig. 3)",
        "force_err_rms_N": "F_x tracks f_d with some noise, also on the A255 (Fig. 4)",
        "observer_err_max_deg": "very good (Fig. 5)",
        "dropped": "no",
    }
    baselines = ("observer", "numdiff")
    if quick:
        kw = {"schedule": "circle", "time_scale": 0.2}
        ideal = [
            {
                "scenario": f"circle_x0.2_{b}",
                "baseline": b,
                "env_kwargs": kw,
                "reset_options": {},
                "seeds": [0],
                "paper": paper,
            }
            for b in baselines
        ]
        return ideal + [
            {
                "scenario": f"hardware_full_x0.25_{b}",
                "baseline": b,
                "env_kwargs": {"schedule": "full", "time_scale": 0.25},
                "conditions": "hardware",
                "reset_options": {},
                "seeds": [0],
                "paper": paper,
            }
            for b in baselines
        ]
    cases = []
    for shared in (False, True):
        for b in baselines:
            cases.append(
                {
                    "scenario": f"full_80s_{'shared' if shared else 'own'}_sensor_{b}",
                    "baseline": b,
                    "env_kwargs": {"schedule": "full", "shared_sensor": shared},
                    "reset_options": {},
                    "seeds": [0, 1, 2, 3, 4],
                    "paper": paper,
                }
            )
    for b in baselines:  # coarse encoders (2e-4 rad): where numdiff should suffer
        cases.append(
            {
                "scenario": f"full_80s_encoder2e-4_{b}",
                "baseline": b,
                "env_kwargs": {"schedule": "full", "encoder_resolution": 2e-4},
                "reset_options": {},
                "seeds": [0, 1],
                "paper": paper,
            }
        )
    # the hardware profile: the bar cases (own sensors, 5 seeds), then the paper's experiment
    # with the A465's sensor in both laws (A7)
    for shared, seeds in ((False, [0, 1, 2, 3, 4]), (True, [0, 1])):
        for b in baselines:
            cases.append(
                {
                    "scenario": f"hardware_full_80s_{'shared' if shared else 'own'}_sensor_{b}",
                    "baseline": b,
                    "env_kwargs": {"schedule": "full", "shared_sensor": shared},
                    "conditions": "hardware",
                    "reset_options": {},
                    "seeds": seeds,
                    "paper": paper,
                }
            )
    return cases


def robustness_cases() -> list[dict]:
    """One entry per baseline on the circle (the constrained main scenario) at a fifth of its
    time (10 s), which the evaluation sweeps over the sensor noise and the pad friction on the
    ideal profile. The friction here is the grip itself: below about 0.1 the squeeze cannot
    hold the box's weight (2 mu f_d >= m g: mu >= 0.1 at 15 N) and it drops (the metrics are
    those of the episode so far)."""
    return [
        {
            "scenario": "circle_x0.2",
            "baseline": b,
            "env_kwargs": {"schedule": "circle", "time_scale": 0.2},
            "reset_options": {},
            "seeds": [0],
            "metric": "force_err_rms_N",
            "metric_label": "force RMS error, worst arm (N)",
        }
        for b in ("observer", "numdiff")
    ]


# the module docstring (Gymnasium's sections, with the conditions table) is the env's manual
__doc__ = __doc__.replace("{conditions}", condition_table_md(CONDITIONS))
CooperativeGraspEnv.__doc__ = __doc__
