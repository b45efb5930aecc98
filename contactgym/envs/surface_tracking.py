"""SurfaceTracking-v0: position/force tracking on an unknown surface (thesis ch. 3 and 5).

## Description
The thesis's planar CRS A465 (joints 2, 3 and 5, renamed 1-3; robot ``a465_planar``) moves in a
vertical plane with gravity along -y. Its 1 cm ball tip rests on a rigid surface body (a line or a
circle of the x-y plane, extruded along z) and must slide along it following a desired
*tangential progress* while pressing with a desired normal force lambda_d(t). The surface itself is
unknown to the controller: the task states the progress reference (the x-profile of the thesis's
plane runs, or the arc parameter theta of its circle run), lambda_d(t) and the one known surface
point where the tip starts (thesis Assumption 3.1).

| scenario | true surface | progress (quintic) | lambda_d (N) | T | run |
|---|---|---|---|---|---|
| ``plane60`` | 60 deg line, (0.482, 0.154) | x +3 cm, 8 s | 30 + 10 sin 0.75t | 4 ms | 12 s |
| ``plane80`` | 79.76 deg line, (0.484, 0.344) | x +2 cm, 8 s | 50 + 15 sin wt | 3 ms | 12 s |
| ``circle`` | R 0.28, centre (0.3, 0) | theta 46->135 deg, 10 s | 50 + 15 sin wt | 3 ms | 14 s |
| ``random`` | drawn, see below | x or theta, 8 s | 50 + 15 sin wt | 3 ms | 10 s |

(Thesis sections 5.1.1, 5.2.1a, 5.2.1b; w = 2 pi/t_f, and lambda_d = 50 after t_f.) The plane80
normal is (-sin 79.76, cos 79.76); its x-travel is not in the thesis (docs/papers.md T13: +2 cm).
``random`` draws a plane or a circle from :func:`random_surface_distribution` (documented
ranges, the path reachable and away from the q2 = 0 singularity).

``plane60`` uses the differencing delay tau = T = 4 ms of the local estimate (controller context
``delay_steps``). The initial estimates handed to the adaptive baseline are the thesis's
(plane80: normal (-sin 60, cos 60); circle: R^ = 0.32, h^ = 0.22); ``plane60`` has none in the
thesis and gets a 45 deg line through the start point.

An explicit surface replaces the scenario's: ``options={"surface": {"kind": "plane", "point":
[x0, y0], "angle_deg": a}}`` (optional ``"travel"`` in m along x, default 0.02, and
``"estimate_angle_deg"``, default a - 15) or ``{"kind": "circle", "center": [h, k], "radius": R,
"start_deg": a}`` (optional ``"travel_deg"``, default 40, and ``"estimate_radius"``, default 1.1 R;
the estimated circle passes through the start point with the known centre height k), with the
``random`` task defaults. theta is the polar angle about the true centre (the desired point on the
true surface is the true circle at theta_d; the adaptive law places it on its estimated circle,
thesis 5.15-5.16). The circle reference starts at the start point's angle, except in ``circle``,
which follows the thesis literally: theta_d(0) = 46 deg while the tip starts at the intersection
of the true and estimated circles, 66.8 deg on the true circle (53.5 deg on the estimate;
docs/papers.md T12), i.e. 10 cm of arc from the desired point.

## Action Space
``Box(-1, 1, (3,), float32)``: joint torques normalised by the torque limits (250, 150, 40) N m of
the A465 table (``controller_context().torque_limit``); out-of-range actions are clipped,
NaN/inf or a wrong shape raise ``ValueError``.

## Observation Space
``Dict`` of unbounded float64 boxes (``observation_fields``; the true surface never appears in
it); progress is x in m (plane runs) or theta in rad (circle runs):

| key | shape | unit | meaning |
|---|---|---|---|
| ``q`` | (3,) | rad | joint positions (encoder counts, Conditions) |
| ``dq`` | (3,) | rad/s | joint velocities (or their filtered differences, Conditions) |
| ``force`` | (2,) | N | measured contact force on the tip, base frame, noise included |
| ``pose`` | (3,) | m, m, rad | tip centre x, y and tool angle phi, fk(q) |
| ``progress_ref`` | (3,) | m or rad | desired progress p_d, p_d', p_d'' |
| ``force_ref`` | (2,) | N, N/s | lambda_d and lambda_d' |
| ``time`` | (1,) | s | episode time |

## Rewards
The sum of four terms (``info["reward_terms"]``, in this order):
``position`` = -w_p (e_p / 1 cm)^2, ``orientation`` = -w_o (e_phi / 5 deg)^2, ``force`` =
-w_f (e_lambda / 10 N)^2 and ``contact`` = -w_c while the tip is off the surface (0 in contact),
with the weights w_p, w_o, w_f, w_c the arguments ``position_weight`` (1), ``orientation_weight``
(0.2), ``force_weight`` (1) and ``contact_weight`` (10): e_p is the distance of the tip from the
desired point on the true surface, e_phi the tool angle error relative to the true normal,
e_lambda = lambda - lambda_d.

## Starting State
The tip centre rests on the true surface at the start point (at Bullet's 1e-5 m slop depth), the
tool pointing into the surface (phi = atan2(-n_y, -n_x)), elbow up, at rest. Before t = 0 the
env holds the arm for 5 physics steps (the clock then restarts at 0) with, by the condition
``preload``: the static torque g(q0) - J_phi^T lambda_d(0) of the true surface (ideal profile),
so the first observation already carries the contact force lambda_d(0); or gravity
compensation g(q0) alone (hardware profile: the thesis's E1 found its start point by contact
detection), so the arm starts at rest on the surface with no contact force and the controller
must build it up (the contact transient that E1's 66 % force overshoot measures).

## Episode End
Truncated at the scenario's duration. Terminated when the tip leaves the surface by more than
``max_separation`` (5 cm, phi > 0.05) or on instability (non-finite state, penetration > 1 cm or a
contact force above ``max_contact_force``, twice the largest tip force the torque limits hold at
the start pose, about 3 kN: ``info["unstable"]``, ``episode_metrics["implausible_force"]``).
Registered with ``max_episode_steps=4667``, the longest scenario (``circle``: 14 s at 3 ms;
``plane80`` 4000, ``plane60`` 3000, ``random`` and ``surface`` 3334), so the registry's TimeLimit
never cuts an episode; a ``TimeLimit`` cut (``gymnasium.make(..., max_episode_steps=n)``) gets
``info["episode_metrics"]`` of the episode so far.

## Metrics (``info["episode_metrics"]`` at the last step)
``pos_err_max_mm`` / ``pos_err_final_mm``: max distance of the tip from the desired point on the
true surface over the episode / over its last 20%; ``orient_err_max_deg`` /
``orient_err_final_deg`` likewise for |phi - phi_true| (true normal at the tip's foot point);
``force_err_max_N`` / ``force_err_final_N``: max |lambda - lambda_d| (all / last 20%);
``force_overshoot_pct``: max (lambda - lambda_d)/lambda_d over the episode (docs/papers.md T25);
``param_conv_time_s``: time after which ||theta^_S - theta_S||/||theta_S|| stays below 1% (NaN
for a policy that reports no estimate; a policy reports theta^_S through the write-only
``controller_context().report_estimate``); ``contact_losses``: contact -> no-contact
transitions; ``unstable``; ``success``: complete, stable, no contact loss, final force error
< 2 N and final position error < 2 mm (``info["is_success"]`` is the same test on the current
sample). ``env.unwrapped.episode_log`` holds the time series (``log_columns``, one row per
control step from t = 0, plus ``theta_true`` and, where a policy reports its estimate,
``theta_hat``, ``t_theta`` and ``param_err``).

## Arguments
``gymnasium.make("contactgym/SurfaceTracking-v0", max_separation=0.05, position_weight=1.0,
orientation_weight=0.2, force_weight=1.0, contact_weight=10.0, conditions="ideal",
randomize=False, <one argument per condition>, render_mode=None, physics=None)`` (``params``):
``max_separation`` (m) the separation that ends the episode; the weights of Rewards; the
conditions (next section). Reset options (``reset_options``): ``scenario`` (default ``plane80``)
or ``surface`` (Description), not both, ``randomize`` and each condition.
The controller context (:class:`SurfaceTrackingContext`) holds the arm's model, the control
period, the torque limits, the tip radius, the known start point, the progress kind, the
surface's kind, the initial estimate, the known centre height, the delay and the write-only
``report_estimate``.

## Conditions
The sensing and environment conditions (``contactgym.envs.conditions``): ``conditions="ideal"``
(the default: exact sensing, frictionless, the rigid arm, the pre-load; the thesis's
simulations) or ``"hardware"`` (the thesis's E1 experiment on the real A465;
``contactgym/SurfaceTrackingHardware-v0``); an explicit argument or reset option overrides one
condition (``friction=0.2``); ``randomize=True`` draws each condition with a range from it per
episode. ``env.conditions`` holds the episode's values, ``env.nominal_conditions`` what the
baselines are told (the rated values), which size their hardware additions
(docs/conditions/surface_tracking.md).

{conditions}

- ``friction``: the surface body's Coulomb coefficient (the tip's is 1 where it is > 0,
  PyBullet multiplies them); the observed ``force`` includes the friction force.
- ``force_noise``, ``force_bias``: Gaussian noise per axis and sample, and an offset per axis
  drawn once per episode from N(0, ``force_bias``^2) and held
  (:class:`~contactgym.sim.ForceNoise`); on ``force`` only (metrics and ``info`` use the true
  force).
- ``encoder_resolution``: ``q`` in counts of this size (round half to even, ``sim.quantise``),
  ``pose`` = fk(``q``); the metrics use the true pose.
- ``velocity`` = ``filtered``: ``dq`` is the backward difference of the counted ``q`` over the
  control period through a first-order low-pass at ``velocity_cutoff_hz``
  (``sim.FilteredDifference``, at rest at t = 0), as the thesis differentiated numerically.
- ``motor_dynamics``: the DC motors of (B.36)-(B.39), Table B.3, at the torque level (the
  action stays the torque): joint damping d_i + r_i^2 (f_mi + K_ai K_bi / R_ai) = (323.6,
  323.5, 234.9) N m s/rad, exact; the reflected rotor inertia r_i^2 J_mi = (0.903, 0.903,
  0.049) kg m^2 added to link i's inertia, exact for joint 1, approximate for joints 2 and 3
  (the added inertia turns with its link, so H11 and H12 gain 0.952 and H13, H23 0.049 kg m^2
  of coupling that (B.36)'s diagonal D_n^-1 D_j does not have; a rotor geared to its joint
  alone would need a body of its own).
- ``preload``: Starting State.

## Physics
PyBullet, rigid contact (no contact stiffness, Bullet's 1e-5 m slop), physics step dt = 0.5 ms,
the control period T of the scenario is an integer number of physics steps (6 or 8, torque held:
the plant on a grid of T/6 or T/8, docs/papers.md C5; a ``physics`` dt must divide T),
10 solver iterations, gravity (0, -9.81, 0), restitution 0, link damping zeroed, URDF joint
damping (2.6, 2.5, 1.5) N m s/rad; the rigid arm, or with ``motor_dynamics`` the motor model
of Conditions. The surface body is offset by
the tip radius, so phi(tip centre) = 0 at contact. A circle is built as a ball whose equator
is the circle (the same surface in the plane z = 0 where the tip moves): Bullet's sphere-sphere
contact is analytic, whereas its cylinder contact gave normal-direction noise of ~1e-3 and
one-sample force spikes of ~20 N while sliding. ``info["contact_force"]`` and the metrics use
the summed normal force of ``getContactPoints`` (the force the tip feels, checked in the tests);
the observed ``force`` is the total contact force (normal + friction) plus the sensor noise.

## Rendering
The arm and the surface seen from above, in the arm's plane (``camera``). ``playback_speed =
1.0``: real time, in the GUI and in videos (``render_mode="rgb_array_list"``, 30 fps): a frame
every 33 ms of simulated time, every 8th to 11th control step (3-4 ms); a 12 s scenario is a
12 s clip.

## Version History
- v0: initial release (the physics step went from 1 ms to 0.5 ms with the control periods
  unchanged; the thesis runs' maximum errors and overshoots moved by < 2 %).
- Same id, on the declarative env skeleton: every evaluation figure bitwise unchanged; unknown
  arguments raise ``ValueError`` (was ``TypeError``); reward weights are arguments with the old
  constants as defaults and ``info["reward_terms"]`` holds the terms: params
  ``position_weight``/``orientation_weight``/``force_weight``/``contact_weight``; a termination
  at the very last step is now also ``truncated``.
- Same id, with the conditions schema (``conditions="ideal"`` is the default and reproduces
  every earlier figure bitwise; ``contactgym/SurfaceTrackingHardware-v0`` is the hardware
  profile): the argument ``force_noise``, a dict of ForceNoise fields, became the float
  ``force_noise`` (its ``sigma``) and the float ``force_bias`` (its ``bias_std``; the fixed
  ``bias`` field is gone); ``friction`` moved from the env's arguments to its conditions (same
  name and meaning, now also a reset option); new conditions ``encoder_resolution``,
  ``velocity``, ``velocity_cutoff_hz``, ``motor_dynamics`` and ``preload``; the controller
  context carries ``conditions`` (the nominal ones) and a model with the motors lumped where
  ``motor_dynamics`` is nominally on.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass
from operator import mul

import numpy as np

from .. import metrics as M
from ..models.arms import A465_PLANAR, PlanarA465Model, motor_terms, planar_a465_spec
from ..models.constraints import Circle, Plane, Sphere, tool_angle, wrap_angle
from ..models.trajectories import quintic, sine_force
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
from .base import ContactEnv, torque_action_space
from .conditions import Condition, Range, condition_table_md
from .schema import Column, ControllerContext, Field, Param, check_params

TIP_RADIUS = A465_PLANAR["tip_radius"]


@dataclass(frozen=True)
class Task:
    """A scenario fully stated: the true surface (env only) and what the controller is told."""

    name: str
    surface: object  # Plane or Circle (true)
    start: np.ndarray  # known start point on the surface (2,)
    progress: str  # "x" or "angle"
    p0: float  # progress at t = 0 (x in m, or theta in rad)
    p1: float  # progress at t_f
    t_f: float
    duration: float
    force_mean: float
    force_amp: float
    force_omega: float
    force_t_end: float | None
    control_dt: float
    delay_steps: int
    estimate: np.ndarray  # initial theta_S^ for the adaptive baseline
    known_k: float = 0.0  # the circle's known centre height (thesis: 0)

    def references(self, t: float) -> tuple:
        """(p_d, p_d', p_d'', lambda_d, lambda_d') at ``t`` as floats: the quintic progress from
        p0 to p1 (thesis 5.7) and the force profile (5.3)/(5.11)."""
        s, ds, dds = quintic(t, 0.0, self.t_f)
        d = self.p1 - self.p0
        lam, dlam = sine_force(
            t, self.force_mean, self.force_amp, self.force_omega, self.force_t_end
        )
        return self.p0 + s * d, ds * d, dds * d, float(lam), float(dlam)

    def progress_ref(self, t) -> np.ndarray:
        """(p_d, p_d', p_d'') at ``t``."""
        return np.array(self.references(t)[:3])

    def force_ref(self, t) -> np.ndarray:
        """(lambda_d, lambda_d') at ``t``."""
        return np.array(self.references(t)[3:])

    def desired_point(self, p) -> tuple:
        """The desired point (x, y) on the TRUE surface for progress p (metrics and reward
        only): the plane's point at abscissa p, or the circle's at the polar angle p."""
        if self.progress == "x":
            return p, self.surface.height_at(p)
        return tuple(self.surface.point_at(math.degrees(p)).tolist())

    def errors(self, x, p) -> tuple:
        """The tracking errors of the tip pose x = (x, y, phi) at progress p on the TRUE surface
        (Metrics): (x_d, phi_true, ||x - x_d||, wrap(phi - phi_true), phi(x)), with x_d the
        desired point and phi_true the tool angle of the true normal at the tip's foot point."""
        xd, surf = self.desired_point(p), self.surface
        e_x, e_y = x[0] - xd[0], x[1] - xd[1]
        phi_true = tool_angle(surf.foot_normal(x))
        e_phi = wrap_angle(x[2] - phi_true)
        return xd, phi_true, math.sqrt(e_x * e_x + e_y * e_y), e_phi, surf.phi(x)


def _circle_through(point, radius, k, center_x_near):
    """Circle of given radius with centre height k through ``point`` (centre nearest a guess)."""
    dy = point[1] - k
    if radius <= abs(dy):
        raise ValueError("estimated circle radius too small to pass through the start point")
    dx = np.sqrt(radius**2 - dy**2)
    hs = np.array([point[0] - dx, point[0] + dx])
    h = hs[np.argmin(np.abs(hs - center_x_near))]
    return Circle(np.array([h, k]), radius)


def _plane_task(name, point, angle_deg, travel, est_angle_deg, **kw):
    surf = Plane.from_angle(point, angle_deg)
    est = Plane.from_angle(point, est_angle_deg).normal
    p = np.asarray(point, float)
    x0 = float(p[0])
    return Task(name, surf, p, "x", x0, x0 + travel, estimate=est, known_k=0.0, **kw)


def _circle_task(name, center, radius, start_deg, travel_deg, est_radius, ref_start_deg=None, **kw):
    surf = Circle(np.asarray(center, float), radius)
    start = surf.point_at(start_deg)
    est = _circle_through(start, est_radius, surf.center[1], surf.center[0])
    th0 = float(np.deg2rad(ref_start_deg if ref_start_deg is not None else start_deg))
    return Task(
        name,
        surf,
        start,
        "angle",
        th0,
        th0 + float(np.deg2rad(travel_deg)),
        estimate=np.array([1.0 / est.radius, est.center[0] / est.radius]),
        known_k=float(surf.center[1]),
        **kw,
    )


_S1_FORCE = dict(force_mean=50.0, force_amp=15.0)
_RANDOM_DEFAULTS = dict(
    t_f=8.0,
    duration=10.0,
    force_omega=2 * np.pi / 8.0,
    force_t_end=8.0,
    control_dt=0.003,
    delay_steps=1,
    **_S1_FORCE,
)


def _thesis_circle_start():
    """The intersection of the true circle (0.3, 0; 0.28) and the estimate (0.22, 0; 0.32)."""
    h, R, he, Re = 0.3, 0.28, 0.22, 0.32
    x = (Re**2 - R**2 + h**2 - he**2) / (2 * (h - he))
    y = np.sqrt(R**2 - (x - h) ** 2)
    return np.rad2deg(np.arctan2(y, x - h))


def scenario_task(name: str) -> Task:
    """The thesis's runs (thesis ch. 5) as tasks; see the module docstring's table."""
    if name == "plane60":
        return _plane_task(
            name, (0.482, 0.154), 60.0, 0.03, 45.0,
            t_f=8.0, duration=12.0, force_mean=30.0, force_amp=10.0, force_omega=0.75,
            force_t_end=None, control_dt=0.004, delay_steps=1,
        )  # fmt: skip
    if name == "plane80":
        return _plane_task(
            name, (0.484, 0.344), 79.76, 0.02, 60.0,
            t_f=8.0, duration=12.0, force_omega=2 * np.pi / 8.0, force_t_end=8.0,
            control_dt=0.003, delay_steps=1, **_S1_FORCE,
        )  # fmt: skip
    if name == "circle":
        return _circle_task(
            name, (0.3, 0.0), 0.28, _thesis_circle_start(), 135.0 - 46.0, 0.32,
            ref_start_deg=46.0, t_f=10.0, duration=14.0, force_omega=2 * np.pi / 10.0,
            force_t_end=10.0, control_dt=0.003, delay_steps=1, **_S1_FORCE,
        )  # fmt: skip
    raise ValueError(f"unknown scenario {name!r}; expected one of {SCENARIOS}")


SCENARIOS = ("plane60", "plane80", "circle", "random")
DEFAULT_SCENARIO = "plane80"


def random_surface_distribution() -> dict:
    """The documented ranges the ``random`` scenario draws from (uniform in each)."""
    return {
        "kind": {"plane": 0.5, "circle": 0.5},
        "plane": {
            "point_x": (0.42, 0.52),
            "point_y": (0.10, 0.34),
            "angle_deg": (-20.0, 75.0),
            "travel": (0.015, 0.03),
            "travel_sign": (-1, 1),
            "estimate_offset_deg": (10.0, 20.0),
            "estimate_offset_sign": (-1, 1),
        },
        "circle": {
            "radius": (0.22, 0.34),
            "center_x": (0.2, 0.35),
            "start_deg": (50.0, 80.0),
            "travel_deg": (25.0, 45.0),
            "estimate_radius_factor": (1.05, 1.15),
        },
        "checks": "the whole path reachable elbow-up with |sin q2| >= 0.25 (away from the "
        "singularity q2 = 0); otherwise redrawn",
    }


def _path_ok(task: Task, model: PlanarA465Model) -> bool:
    for p in np.linspace(task.p0, task.p1, 15):
        x = task.desired_point(p)
        try:
            q = model.ik(np.array([x[0], x[1], tool_angle(task.surface.grad(x))]))
        except ValueError:
            return False
        if abs(np.sin(q[1])) < 0.25:
            return False
    return True


def draw_random_task(rng: np.random.Generator, model: PlanarA465Model) -> Task:
    dist = random_surface_distribution()
    for _ in range(200):
        if rng.uniform() < dist["kind"]["plane"]:
            d = dist["plane"]
            a = rng.uniform(*d["angle_deg"])
            off = rng.uniform(*d["estimate_offset_deg"]) * rng.choice(d["estimate_offset_sign"])
            task = _plane_task(
                "random",
                (rng.uniform(*d["point_x"]), rng.uniform(*d["point_y"])),
                a,
                rng.uniform(*d["travel"]) * rng.choice(d["travel_sign"]),
                a + off,
                **_RANDOM_DEFAULTS,
            )
        else:
            d = dist["circle"]
            R = rng.uniform(*d["radius"])
            task = _circle_task(
                "random",
                (rng.uniform(*d["center_x"]), 0.0),
                R,
                rng.uniform(*d["start_deg"]),
                rng.uniform(*d["travel_deg"]),
                R * rng.uniform(*d["estimate_radius_factor"]),
                **_RANDOM_DEFAULTS,
            )
        if _path_ok(task, model):
            return task
    raise RuntimeError("could not draw a reachable random surface")  # pragma: no cover


def _not_vertical(angle_deg: float) -> float:
    if abs(math.cos(math.radians(angle_deg))) < 0.1:
        raise ValueError("the line is too close to vertical: the x-progress is undefined")
    return angle_deg


#: the keys of the ``surface`` reset option, per kind (a default of None: required)
SURFACE_KEYS = {
    "plane": (
        Param("kind", kind="str", choices=("plane",)),
        Param("point", kind="vector", size=2, unit="m", doc="the known start point on the line"),
        Param("angle_deg", check=_not_vertical, unit="deg", doc="the line's angle from x"),
        Param("travel", 0.02, unit="m", doc="x-travel of the progress reference"),
        Param(
            "estimate_angle_deg", optional=True, unit="deg", doc="initial estimate (angle_deg - 15)"
        ),
    ),
    "circle": (
        Param("kind", kind="str", choices=("circle",)),
        Param("center", kind="vector", size=2, unit="m", doc="centre (h, k)"),
        Param("radius", low=TIP_RADIUS, open_low=True, unit="m", doc="radius R"),
        Param("start_deg", unit="deg", doc="polar angle of the start point"),
        Param("travel_deg", 40.0, unit="deg", doc="travel of the progress reference"),
        Param("estimate_radius", optional=True, unit="m", doc="initial estimate R^ (1.1 R)"),
    ),
}


def task_from_surface(d: dict) -> Task:
    """The task of an explicit surface (the ``surface`` reset option, module docstring) with the
    random-task defaults; ValueError naming what is wrong."""
    if not isinstance(d, dict):
        raise ValueError(f"surface must be a dict, got {type(d).__name__}")
    kind = d.get("kind")
    if kind not in SURFACE_KEYS:
        raise ValueError(f"surface kind must be 'plane' or 'circle', got {kind!r}")
    schema = {p.name: p for p in SURFACE_KEYS[kind]}
    for name, p in schema.items():
        if p.default is None and not p.optional and name not in d:
            raise ValueError(f"{kind} surface is missing the key {name!r}")
    v = check_params(schema, d, f"{kind} surface key", fill_defaults=True)
    if kind == "plane":
        a = v["angle_deg"]
        est = a - 15.0 if v["estimate_angle_deg"] is None else v["estimate_angle_deg"]
        task = _plane_task("surface", v["point"], a, v["travel"], est, **_RANDOM_DEFAULTS)
    else:
        R = v["radius"]
        est = 1.1 * R if v["estimate_radius"] is None else v["estimate_radius"]
        task = _circle_task(
            "surface", v["center"], R, v["start_deg"], v["travel_deg"], est, **_RANDOM_DEFAULTS
        )
    if not _path_ok(task, PlanarA465Model()):
        raise ValueError("its path is out of reach or too close to the singularity q2 = 0")
    return task


#: the A465's joint encoders: 1000-line incremental encoders read in quadrature (4000 counts per
#: motor revolution) behind the r = 100 gears of thesis Table B.3, i.e. 2 pi / 400000 rad per
#: count at the joint (an assumption: the thesis does not give the encoders; one count of joint
#: 1 moves the tip by about 0.01 mm)
A465_ENCODER_RESOLUTION = 2.0 * math.pi / (4000 * 100)

#: the sensing and environment conditions (contactgym.envs.conditions; module docstring,
#: Conditions): ideal = the exact world of the thesis's simulations (today's defaults), hardware
#: = its E1 experiment on the real A465
CONDITIONS = (
    Condition(
        "friction",
        0.0,
        0.1,
        Range(0.0, 0.3),
        "assumption (docs/papers.md T26): Coulomb mu about 0.1 at the JR3's ball tip, which the "
        "thesis fitted to reduce friction (sec. 5.1.1)",
    ),
    Condition(
        "force_noise",
        0.0,
        0.5,
        Range(0.0, 1.0),
        "assumption (docs/papers.md T26): sigma 0.5 N per axis and sample, the low end of the "
        "0.5-1 N that a JR3 shows unfiltered (the thesis calls phi_d noisy, sec. 5.1.1)",
    ),
    Condition(
        "force_bias",
        0.0,
        0.5,
        Range(0.0, 1.0),
        "assumption: the offset left after taring the sensor before the run (drift over a run "
        "of seconds), std 0.5 N per axis, drawn once per episode and held",
    ),
    Condition(
        "encoder_resolution",
        0.0,
        A465_ENCODER_RESOLUTION,
        None,
        "assumption: 1000-line encoders in quadrature behind the r = 100 gears (Table B.3), "
        "2 pi / 400000 rad per count",
    ),
    Condition(
        "velocity",
        "exact",
        "filtered",
        None,
        "thesis sec. 5.1.1: the velocities were differentiated numerically (docs/papers.md T26)",
    ),
    Condition(
        "velocity_cutoff_hz",
        50.0,
        50.0,
        None,
        "assumption: 50 Hz, below the 125-167 Hz Nyquist rate of T = 3-4 ms and well above the "
        "few-Hz bandwidth of the laws; one count per period reads as about 3 mrad/s",
    ),
    Condition(
        "motor_dynamics",
        False,
        True,
        None,
        "thesis App. B (B.36)-(B.39), Table B.3: reflected rotor inertia r^2 J_m and damping "
        "r^2 (f_m + K_a K_b / R_a), about 100 times the link damping (docs/papers.md T7)",
    ),
    Condition(
        "preload",
        True,
        False,
        None,
        "thesis sec. 5.1.1: the start point was found by contact detection; the arm then rests "
        "on the surface with gravity compensation only (no press along the true normal)",
        param=Param(
            "preload",
            True,
            kind="bool",
            doc="before t = 0 the env holds the arm with g(q0) - J_phi^T lambda_d(0) of the TRUE "
            "surface (True) or with gravity compensation g(q0) only (False)",
        ),
    ),
)


# the docstring's Conditions table, from the declarations
__doc__ = __doc__.replace("{conditions}", condition_table_md(CONDITIONS))


def _add_motor_dynamics(robot) -> None:
    """The DC motors of thesis (B.36)-(B.39), Table B.3, in the plant (motor_dynamics=True),
    (H + D_n^-1 D_j) q'' + C q' + (D + D_n^-1 D_f) q' + g = tau at the torque level, through the
    robot's link dynamics:

    - damping, exact: each joint's damping becomes d_i + r_i^2 (f_mi + K_ai K_bi / R_ai), i.e.
      (2.6, 2.5, 1.5) + (321.0, 321.0, 233.4) N m s/rad (Bullet's ``jointDamping``);
    - inertia, approximated: the reflected rotor inertia r_i^2 J_mi (0.903, 0.903, 0.049 kg m^2)
      is added to link i's inertia about its centre of mass. For joint 1 that is exact (link 1
      turns at q1', so H11 gains r^2 J_m1 alone); for joints 2 and 3 the added inertia turns with
      its link (at q1' + q2', q1' + q2' + q3') instead of at q_i' alone, so besides the diagonal
      terms of (B.36) H11 and H12 gain 0.952, and H13, H22 - r^2 J_m2 and H23 gain 0.049
      kg m^2 of coupling that the model's diagonal D_n^-1 D_j does not have (the arm's own H11 is
      about 6-7 kg m^2). A rotor turning at q_i' alone needs a body geared to the joint, which
      the robot's link dynamics cannot express.
    """
    inertia, damping, _ = motor_terms()
    robot.set_joint_damping(robot.damping + damping)
    for i, (j, link) in enumerate(zip(robot.joint_ids, planar_a465_spec().links, strict=False)):
        ixx, iyy, izz = link.inertia
        # iyy takes the same amount so the tensor stays physical (ixx + iyy >= izz); the arm
        # turns about z only
        robot.set_dynamics(
            link=j, localInertiaDiagonal=[ixx, iyy + float(inertia[i]), izz + float(inertia[i])]
        )


@dataclass(frozen=True)
class SurfaceTrackingContext(ControllerContext):
    """What the surface-tracking baselines know at ``reset``: the arm, the known start point
    (thesis Assumption 3.1), the surface's structure but not its parameters (Assumption 3.2),
    and the initial estimate. Never the true surface."""

    #: the planar A465's closed-form model (kinematics, dynamics, regressor)
    model: PlanarA465Model
    #: radius of the tip ball (m)
    tip_radius: float
    #: the known start point on the surface (m), (2,)
    start_point: np.ndarray
    #: "x" (plane runs: the x-profile) or "angle" (circle runs: the polar angle theta)
    progress: str
    #: the surface's parametrisation, "plane" or "circle" (its parameters are unknown)
    surface_kind: str
    #: theta_S^(0), the adaptive law's initial estimate
    initial_estimate: np.ndarray
    #: the circle centre's known height k (thesis 5.12; 0 for a plane)
    known_offset: float
    #: tau / T, the local estimate's differencing delay in samples (5.1)
    delay_steps: int
    #: write-only: a policy reports theta^_S once per control step; the env logs it
    report_estimate: Callable[[np.ndarray], None]


_FIVE_DEG = math.radians(5.0)


class SurfaceTrackingEnv(ContactEnv):
    __doc__ = __doc__

    physics = PhysicsSettings(dt=5e-4, steps_per_control=6, gravity=(0.0, -9.81, 0.0))
    action_floats = True  # the laws run on floats: _apply_action takes the action's floats
    baselines = {
        "pid_local": "contactgym.controllers.surface_pid:make_pid_local",
        "adaptive": "contactgym.controllers.surface_adaptive:make_adaptive",
    }
    max_penetration = 0.01
    condition_table = CONDITIONS
    camera = {"eye": (0.3, 0.3, 1.6), "target": (0.3, 0.3, 0.0), "up": (0.0, 1.0, 0.0)}
    playback_speed = 1.0
    params = (
        Param(
            "max_separation",
            0.05,
            low=0.0,
            open_low=True,
            unit="m",
            doc="phi(x) of the true surface beyond which the episode terminates",
        ),
        Param("position_weight", 1.0, low=0.0, doc="weight of (e_p / 1 cm)^2"),
        Param("orientation_weight", 0.2, low=0.0, doc="weight of (e_phi / 5 deg)^2"),
        Param("force_weight", 1.0, low=0.0, doc="weight of (e_lambda / 10 N)^2"),
        Param("contact_weight", 10.0, low=0.0, doc="penalty per step without contact"),
    )
    reset_options = (
        Param("scenario", DEFAULT_SCENARIO, kind="str", choices=SCENARIOS, doc="the task"),
        Param(
            "surface",
            kind="any",
            check=task_from_surface,
            doc="a plane or circle dict (module docstring, Description)",
        ),
    )
    observation_fields = (
        Field("q", 3, "rad", "joint positions (encoder counts, Conditions)"),
        Field("dq", 3, "rad/s", "joint velocities (or their filtered differences, Conditions)"),
        Field("force", 2, "N", "measured contact force on the tip, base frame, noise included"),
        Field("pose", 3, "m, m, rad", "tip centre x, y and tool angle phi, fk(q)"),
        Field("progress_ref", 3, "m or rad", "desired progress p_d, p_d', p_d''"),
        Field("force_ref", 2, "N, N/s", "lambda_d and lambda_d'"),
        Field("time", 1, "s", "episode time"),
    )
    log_columns = (
        Column("t", (), "s", "time"),
        Column("x", (3,), "m, m, rad", "tip pose (x, y, phi)"),
        Column("x_des", (2,), "m", "desired point on the true surface"),
        Column("phi_des", (), "rad", "tool angle of the true normal at the tip's foot point"),
        Column("pos_err", (), "m", "||x - x_d||"),
        Column("orient_err", (), "rad", "phi - phi_des, wrapped to (-pi, pi]"),
        Column("lam", (), "N", "normal force (sum over the contact points)"),
        Column("lam_d", (), "N", "desired normal force"),
        Column("in_contact", (), "", "the tip touches the surface", bool),
        Column("phi_surface", (), "m", "phi(x) of the true surface (separation)"),
        Column("tau", (3,), "N m", "joint torques applied"),
        Column("n_points", (), "", "contact points", int),
    )

    def _setup(self):
        p = self.params
        self.max_separation = p.max_separation
        # the Rewards' weights, read once per step
        self._weights = (p.position_weight, p.orientation_weight, p.force_weight, p.contact_weight)
        self.model = PlanarA465Model()
        self.torque_limit = self.model.torque_limit
        self._limits = self.torque_limit.tolist()
        self.action_space = torque_action_space(3)
        self.task: Task | None = None

    # ------------------------------------------------------------------ build
    def _build(self, options):
        if "surface" in options and "scenario" in options:
            raise ValueError(
                "reset options 'scenario' and 'surface' exclude each other, got both "
                f"(scenario {options['scenario']!r})"
            )
        if "surface" in options:
            task = options["surface"]  # the Task its check built
        else:
            name = options.get("scenario", DEFAULT_SCENARIO)
            if name == "random":
                task = draw_random_task(self.np_random, self.model)
            else:
                task = scenario_task(name)
        k = round(task.control_dt / self.settings.dt)
        if k < 1 or abs(k * self.settings.dt - task.control_dt) > 1e-12:
            raise ValueError(
                f"physics dt {self.settings.dt} must divide the control period {task.control_dt}"
            )
        self.task = task
        w = self.world
        w.settings = self.settings.with_(steps_per_control=int(k))
        n0 = task.surface.grad(task.start)
        # the tip rests at Bullet's slop depth, where a rigid contact is at equilibrium
        p0 = task.start - self.settings.contact_slop * n0
        q0 = self.model.ik(np.array([p0[0], p0[1], tool_angle(n0)]))
        c = self.conditions  # this episode's conditions (drawn at reset where they are ranges)
        friction = c.friction
        self.robot = Robot(w, "a465_planar", q0=q0, tip_friction=1.0 if friction > 0 else 0.0)
        if c.motor_dynamics:
            _add_motor_dynamics(self.robot)
        self.max_contact_force = self.FORCE_BOUND_FACTOR * self.model.max_tip_force(q0)
        body_shape = task.surface
        if isinstance(body_shape, Circle):
            # a ball whose equator is the circle: in the plane z = 0 it is the same surface, and
            # Bullet's sphere-sphere contact is analytic (the cylinder's GJK contact gave 1e-3
            # normal noise and one-sample force spikes of ~20 N while sliding)
            body_shape = Sphere(np.array([*body_shape.center, 0.0]), body_shape.radius)
        self.body = build_surface(
            w, body_shape, TIP_RADIUS, ContactParameters(lateral_friction=friction), size=0.6
        )
        self.sensor = ContactSensor(w, self.robot.body, self.robot.tip_link, self.body)
        self.noise = ForceNoise(sigma=c.force_noise, bias_std=c.force_bias)
        self._noisy = self.noise.active
        self.bias = self.noise.draw_bias(self.np_random, 2)
        # hold before t = 0 (Starting State): the static torque that presses lambda_d(0) on the
        # true surface (pre-load), or gravity compensation only
        hold = self.model.gravity(q0)
        if c.preload:
            J_phi = n0 @ self.model.jacobian(q0)[:2]
            hold = hold - J_phi * task.force_ref(0.0)[0]
        self.robot.set_torques(hold)
        w.step(5)
        w.time, w.physics_steps = 0.0, 0
        self._estimates = []
        self._tau = tuple(self.robot.torques.tolist())
        self._resolution = c.encoder_resolution
        self._sample()
        # the velocities the robot observes: the simulator's, or filtered backward differences
        # of the encoder positions (the filter starts at rest on the first reading)
        self._velocity_filter = None
        if c.velocity == "filtered":
            self._velocity_filter = FilteredDifference(task.control_dt, c.velocity_cutoff_hz)
            self._velocity_filter.reset(self._q_obs)
        self._after_step(None)  # the log's first row: the state at t = 0

    def controller_context(self) -> SurfaceTrackingContext:
        t = self.task
        return SurfaceTrackingContext(
            dt=self.world.settings.control_dt,
            torque_limit=self.torque_limit.copy(),
            conditions=self.nominal_conditions,
            # the designer's model includes the motors where they are known to be there
            model=PlanarA465Model(motors=bool(self.nominal_conditions.motor_dynamics)),
            tip_radius=TIP_RADIUS,
            start_point=t.start.copy(),
            progress=t.progress,
            surface_kind=t.surface.kind,
            initial_estimate=t.estimate.copy(),
            known_offset=t.known_k,
            delay_steps=t.delay_steps,
            report_estimate=self._estimates.append,
        )

    # ------------------------------------------------------------------ steps
    def _apply_action(self, a):
        self._tau = tuple(map(mul, a, self._limits))  # a * torque_limit
        self.robot.set_torques(self._tau)

    def _sample(self):
        """Read the arm and the contact, and evaluate the references at the world's time: what
        the observation and the log share."""
        self._q, self._dq = self.robot.state_lists()
        self.contact_reading = self.sensor.read()  # the base reads contact and penetration
        self._x = self.model.pose(self._q)  # the true pose fk(q) (errors, log), floats
        if self._resolution > 0:  # the encoders' counts, and the pose the robot computes
            self._q_obs = quantise(self._q, self._resolution)
            self._x_obs = self.model.pose(self._q_obs)
        else:
            self._q_obs, self._x_obs = self._q, self._x
        self._refs = self.task.references(self.world.time)

    def _observe(self):
        self._sample()
        f = self.contact_reading.force_xyz[:2]
        if self._noisy:
            f = self.noise.apply(f, self.bias, self.np_random)
        p, dp, ddp, lam, dlam = self._refs
        dq = self._dq
        if self._velocity_filter is not None:
            dq = self._velocity_filter.update(self._q_obs)
        return {
            "q": self._q_obs,
            "dq": dq,
            "force": f,
            "pose": self._x_obs,
            "progress_ref": (p, dp, ddp),
            "force_ref": (lam, dlam),
            "time": self.world.time,
        }

    def _after_step(self, obs):
        """Log the sample observed last (the true-surface errors are computed here only)."""
        x, r = self._x, self.contact_reading
        lam, lam_d, in_contact = r.normal_force, self._refs[3], r.in_contact
        xd, phi_true, e_p, e_phi, phi_s = self.task.errors(x, self._refs[0])
        self.log.append(
            t=self.world.time, x=x, x_des=xd, phi_des=phi_true, pos_err=e_p, orient_err=e_phi,
            lam=lam, lam_d=lam_d, in_contact=in_contact, phi_surface=phi_s, tau=self._tau,
            n_points=r.n_points,
        )  # fmt: skip
        self._last = (e_p, e_phi, lam, lam_d, in_contact, phi_s)

    def _reward_terms(self, obs):
        """The Rewards section: normalised squared errors on the true surface, weighted."""
        e_p, e_phi, lam, lam_d, in_contact, _ = self._last
        w_p, w_o, w_f, w_c = self._weights
        return {
            "position": -w_p * (e_p / 0.01) ** 2,
            "orientation": -w_o * (e_phi / _FIVE_DEG) ** 2,
            "force": -w_f * ((lam - lam_d) / 10.0) ** 2,
            "contact": 0.0 if in_contact else -w_c,
        }

    def _terminated(self):
        return self._last[5] > self.max_separation

    def episode_duration(self) -> float:
        if self.task is None:
            raise RuntimeError("call reset() first: the episode length depends on the scenario")
        return self.task.duration

    # ---------------------------------------------------------------- metrics
    def _derived_log(self, log):
        if self.task is None:
            return log
        theta = self.task.surface.theta
        log["theta_true"] = theta
        if self._estimates:
            est = np.asarray(self._estimates, float)
            # estimates are reported once per control step, aligned with t[1:]
            log["theta_hat"] = est
            log["t_theta"] = log["t"][: len(est)]
            log["param_err"] = np.linalg.norm(est - theta, axis=1) / np.linalg.norm(theta)
        return log

    def _is_success(self):
        """Per step: in contact, |lambda - lambda_d| < 2 N and position error < 2 mm."""
        e_p, _, lam, lam_d, in_contact, _ = self._last
        return bool(in_contact and abs(lam - lam_d) < 2.0 and e_p < 2e-3)

    def _episode_metrics(self, unstable):
        log = self.episode_log
        t = log["t"]
        lam, lam_d = log["lam"], log["lam_d"]
        m = {
            "pos_err_max_mm": 1e3 * M.max_abs(log["pos_err"]),
            "pos_err_final_mm": 1e3 * M.max_abs(M.tail(log["pos_err"])),
            "orient_err_max_deg": float(np.rad2deg(M.max_abs(log["orient_err"]))),
            "orient_err_final_deg": float(np.rad2deg(M.max_abs(M.tail(log["orient_err"])))),
            "force_err_final_N": M.max_abs(M.tail(lam - lam_d)),
            "force_err_max_N": M.max_abs(lam - lam_d),
            "force_err_rms_N": M.rms(lam - lam_d),
            "pos_err_rms_mm": 1e3 * M.rms(log["pos_err"]),
            "force_overshoot_pct": M.overshoot_pct(lam, lam_d),
            "contact_losses": M.contact_losses(log["in_contact"]),
            "param_conv_time_s": float("nan"),
            "duration_s": float(t[-1]),
            "unstable": bool(unstable),
        }
        if "param_err" in log:
            m["param_conv_time_s"] = M.convergence_time(log["t_theta"], log["param_err"], 0.01)
            m["param_err_final"] = float(log["param_err"][-1])
        complete = self._steps >= self._episode_steps
        m["success"] = bool(
            complete
            and not unstable
            and m["contact_losses"] == 0
            and m["force_err_final_N"] < 2.0
            and m["pos_err_final_mm"] < 2.0
        )
        return m


# --------------------------------------------------------------- evaluation contract
THESIS = {
    "plane60": {
        "pos_err_max_mm": 1.095,
        "orient_err_max_deg": 1.67,
        "force_overshoot_pct": 66.0,
        "force_err_final_N": 5.0,
        "contact_losses": 0,
    },
    "plane80": {
        "pos_err_max_mm": 3.0,
        "pos_err_final_mm": "< 1",
        "orient_err_final_deg": "< 0.5",
        "force_overshoot_pct": 46.0,
        "force_err_final_N": "< 1",
        "param_conv_time_s": 2.0,
        "contact_losses": 0,
    },
    "circle": {
        "pos_err_max_mm": 50.0,
        "pos_err_final_mm": "< 1",
        "orient_err_final_deg": "< 0.5",
        "force_overshoot_pct": 30.0,
        "force_err_final_N": "< 1",
        "param_conv_time_s": 3.0,
        "contact_losses": 0,
    },
    "random": {"contact_losses": 0, "force_err_final_N": "< 2 (our bar)"},
}


#: the thesis's three runs with the baseline each used
THESIS_CASES = (("plane60", "pid_local"), ("plane80", "adaptive"), ("circle", "adaptive"))


def evaluation_cases(quick: bool = False) -> list[dict]:
    """The thesis's runs with the baseline it used (ideal profile), the same without the
    pre-load a real robot cannot have (``*_nopreload``, ideal otherwise), the same on the
    hardware profile (``"conditions": "hardware"``: the SurfaceTrackingHardware-v0 id; seeds
    0-2, quick: 0), plus the random surfaces for both laws, on both profiles (full set only)."""
    out = []
    for scenario, baseline in THESIS_CASES:
        out.append(
            {
                "scenario": scenario,
                "baseline": baseline,
                "env_kwargs": {},
                "reset_options": {"scenario": scenario},
                "seeds": [0],
                "paper": THESIS[scenario],
            }
        )
    for scenario, baseline in THESIS_CASES:
        out.append(
            {
                "scenario": f"{scenario}_nopreload",
                "baseline": baseline,
                "env_kwargs": {"preload": False},
                "reset_options": {"scenario": scenario},
                "seeds": [0],
                "paper": THESIS[scenario],
            }
        )
    for scenario, baseline in THESIS_CASES:
        out.append(
            {
                "scenario": scenario,
                "baseline": baseline,
                "conditions": "hardware",
                "env_kwargs": {},
                "reset_options": {"scenario": scenario},
                "seeds": [0] if quick else [0, 1, 2],
                "paper": THESIS[scenario],
            }
        )
    if not quick:
        for baseline in ("pid_local", "adaptive"):
            out.append(
                {
                    "scenario": "random",
                    "baseline": baseline,
                    "env_kwargs": {},
                    "reset_options": {"scenario": "random"},
                    "seeds": list(range(20)),
                    "paper": THESIS["random"],
                }
            )
        # the random surfaces on the hardware profile: beyond the thesis (E1 was a plane);
        # pid_local's local normal estimate does not survive friction on a curved surface
        for baseline in ("pid_local", "adaptive"):
            out.append(
                {
                    "scenario": "random",
                    "baseline": baseline,
                    "conditions": "hardware",
                    "env_kwargs": {},
                    "reset_options": {"scenario": "random"},
                    "seeds": [0, 1, 2],
                    "paper": {"qualitative": "not in the thesis (E1 ran on a plane)"},
                }
            )
    return out


def robustness_cases() -> list[dict]:
    """One case per baseline on its thesis run, for the force-noise x friction sweep on the
    ideal profile (the evaluation passes ``force_noise`` and ``friction`` as constructor
    arguments; the baselines size their filters from them, as from any nominal condition).
    The full 12 s runs (1-3 s of wall time each)."""
    return [
        {
            "scenario": "plane60",
            "baseline": "pid_local",
            "env_kwargs": {},
            "reset_options": {"scenario": "plane60"},
            "seeds": [0],
            "metric": "pos_err_max_mm",
            "metric_label": "max position error (mm)",
        },
        {
            "scenario": "plane80",
            "baseline": "adaptive",
            "env_kwargs": {},
            "reset_options": {"scenario": "plane80"},
            "seeds": [0],
            "metric": "pos_err_final_mm",
            "metric_label": "final position error (mm)",
        },
    ]


# the module docstring (Gymnasium's sections) is the env's manual
SurfaceTrackingEnv.__doc__ = __doc__
