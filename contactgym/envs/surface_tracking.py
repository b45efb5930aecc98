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
the A465 table (``controller_context()["torque_limit"]``); out-of-range actions are clipped,
NaN/inf or a wrong shape raise ``ValueError``.

## Observation Space
``Dict`` of float64 boxes (the true surface never appears in it):

| key | shape | meaning |
|---|---|---|
| ``q``, ``dq`` | (3,) | joint positions (rad) and velocities (rad/s) |
| ``force`` | (2,) | measured contact force on the tip, base frame (N), with the optional noise |
| ``pose`` | (3,) | tip centre x, y (m) and tool angle phi (rad) |
| ``progress_ref`` | (3,) | desired progress p_d, dp_d/dt, d2p_d/dt2 (x in m, or theta in rad) |
| ``force_ref`` | (2,) | lambda_d (N) and d lambda_d/dt (N/s) |
| ``time`` | (1,) | episode time (s) |

## Rewards
``r = -(w_p (e_p / 1 cm)^2 + w_o (e_phi / 5 deg)^2 + w_f (e_lambda / 10 N)^2) - 10 [no contact]``
with (w_p, w_o, w_f) = (1, 0.2, 1): e_p is the distance of the tip from the desired point on the
true surface, e_phi the tool angle error relative to the true normal, e_lambda = lambda - lambda_d.

## Starting State
The tip centre rests on the true surface at the start point (at Bullet's 1e-5 m slop depth), the
tool pointing into the surface (phi = atan2(-n_y, -n_x)), elbow up, at rest. Before t = 0 the
env holds the arm for 5 physics steps with the static torque g(q0) - J_phi^T lambda_d(0) (true
surface), so the first observation already carries the contact force lambda_d(0) (the clock
then restarts at 0).

## Episode End
Truncated at the scenario's duration. Terminated when the tip leaves the surface by more than
``max_separation`` (5 cm, phi > 0.05) or on instability (non-finite state or penetration > 1 cm,
``info["unstable"]``). Registered with ``max_episode_steps=4667``, the longest scenario (``circle``:
14 s at 3 ms; ``plane80`` 4000, ``plane60`` 3000, ``random`` and ``surface`` 3334), so the
registry's TimeLimit never cuts an episode; a ``TimeLimit`` cut (``gymnasium.make(...,
max_episode_steps=n)``) gets ``info["episode_metrics"]`` of the episode so far.

## Metrics (``info["episode_metrics"]`` at the last step)
``pos_err_max_mm`` / ``pos_err_final_mm``: max distance of the tip from the desired point on the
true surface over the episode / over its last 20%; ``orient_err_max_deg`` /
``orient_err_final_deg`` likewise for |phi - phi_true| (true normal at the tip's foot point);
``force_err_max_N`` / ``force_err_final_N``: max |lambda - lambda_d| (all / last 20%);
``force_overshoot_pct``: max (lambda - lambda_d)/lambda_d over the episode (docs/papers.md T25);
``param_conv_time_s``: time after which ||theta^_S - theta_S||/||theta_S|| stays below 1% (NaN
for a policy that reports no estimate; a policy reports theta^_S through the write-only
``controller_context()["report_estimate"]``); ``contact_losses``: contact -> no-contact
transitions; ``unstable``; ``success``: complete, stable, no contact loss, final force error
< 2 N and final position error < 2 mm (``info["is_success"]`` is the same test on the current
sample). ``env.unwrapped.episode_log`` holds the time series.

## Arguments
``gymnasium.make("contactgym/SurfaceTracking-v0", friction=0.0, force_noise=None,
max_separation=0.05, render_mode=None, physics=None)``: ``friction`` the Coulomb coefficient of
the surface body (the tip's is 1, PyBullet multiplies them); ``force_noise`` a dict of
:class:`~contactgym.sim.ForceNoise` fields (``sigma``, ``bias_std``, ``bias``). Reset options:
``scenario`` and ``surface`` (above).

## Physics
PyBullet, rigid contact (no contact stiffness, Bullet's 1e-5 m slop), physics step dt = 0.5 ms,
the control period T of the scenario is an integer number of physics steps (6 or 8, torque held:
the plant on a grid of T/6 or T/8, docs/papers.md C5; a ``physics`` dt must divide T),
10 solver iterations, gravity (0, -9.81, 0), restitution 0, link damping zeroed, URDF joint
damping (2.6, 2.5, 1.5) N m s/rad; the rigid arm (no motor model). The surface body is offset by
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
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from gymnasium import spaces

from .. import metrics as M
from ..models.arms import A465_PLANAR, PlanarA465Model
from ..models.constraints import Circle, Plane, Sphere, surface_from_dict
from ..models.trajectories import quintic_scalar, sine_force
from ..sim import (
    ContactParameters,
    ContactSensor,
    ForceNoise,
    PhysicsSettings,
    Robot,
    build_surface,
)
from .base import ContactEnv, torque_action_space, vector_box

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

    def progress_ref(self, t):
        s, ds, dds = quintic_scalar(t, self.t_f)
        d = self.p1 - self.p0
        return np.array([self.p0 + s * d, ds * d, dds * d])

    def force_ref(self, t):
        lam, dlam = sine_force(
            t, self.force_mean, self.force_amp, self.force_omega, self.force_t_end
        )
        return np.array([lam, dlam])

    def references(self, t: float) -> tuple:
        """(p_d, p_d', p_d'', lambda_d, lambda_d') at ``t`` as Python floats: the values of
        :meth:`progress_ref` and :meth:`force_ref` (the same operations; math.sin/cos for
        sine_force's np.sin/cos, equal on the scalar path; tested) without their array calls,
        for the per-step hot path."""
        s, ds, dds = quintic_scalar(t, self.t_f)
        d = self.p1 - self.p0
        if self.force_t_end is not None and t > self.force_t_end:
            lam, dlam = self.force_mean, 0.0
        else:
            w = self.force_omega
            lam = self.force_mean + self.force_amp * math.sin(w * t)
            dlam = self.force_amp * w * math.cos(w * t)
        return self.p0 + s * d, ds * d, dds * d, lam, dlam

    def desired_point(self, p):
        """The desired point on the TRUE surface for progress p (metrics and reward only)."""
        if self.progress == "x":
            n, x0 = self.surface.normal, self.surface.point
            return np.array([p, x0[1] - n[0] / n[1] * (p - x0[0])])
        return self.surface.point_at(np.rad2deg(p))


def _circle_through(point, radius, k, center_x_near):
    """Circle of given radius with centre height k through ``point`` (centre nearest a guess)."""
    dy = point[1] - k
    if radius <= abs(dy):
        raise ValueError("estimated circle radius too small to pass through the start point")
    dx = np.sqrt(radius**2 - dy**2)
    hs = np.array([point[0] - dx, point[0] + dx])
    h = hs[np.argmin(np.abs(hs - center_x_near))]
    return Circle(np.array([h, k]), radius)


def _angle_on(circle, point):
    d = np.asarray(point, float) - circle.center
    return float(np.arctan2(d[1], d[0]))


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
        for x in (task.desired_point(p),):
            n = task.surface.grad(x)
            try:
                q = model.ik(np.array([x[0], x[1], np.arctan2(-n[1], -n[0])]))
            except ValueError:
                return False
            if abs(np.sin(q[1])) < 0.25:
                return False
    # the estimated surface's path must be reachable too (the adaptive law plans on it)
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


def task_from_surface(d: dict) -> Task:
    """An explicit surface with the random-task defaults (module docstring); ValueError if bad."""
    if not isinstance(d, dict):
        raise ValueError(f"surface must be a dict, got {type(d).__name__}")
    kind = d.get("kind")
    allowed = {
        "plane": {"kind", "point", "angle_deg", "travel", "estimate_angle_deg"},
        "circle": {"kind", "center", "radius", "start_deg", "travel_deg", "estimate_radius"},
    }
    if kind not in allowed:
        raise ValueError(f"surface kind must be 'plane' or 'circle', got {kind!r}")
    unknown = set(d) - allowed[kind]
    if unknown:
        raise ValueError(
            f"unknown {kind} surface keys {sorted(unknown)}; valid {sorted(allowed[kind])}"
        )
    need = {"plane": ("point", "angle_deg"), "circle": ("center", "radius", "start_deg")}[kind]
    for key in need:
        if key not in d:
            raise ValueError(f"{kind} surface is missing the key {key!r}")
    surf = surface_from_dict(
        {k: d[k] for k in d if k in ("kind", "point", "angle_deg", "center", "radius")}
    )

    def num(key, default):
        v = d.get(key, default)
        try:
            v = float(v)
        except (TypeError, ValueError):
            raise ValueError(f"surface {key!r} must be a number, got {v!r}") from None
        if not np.isfinite(v):
            raise ValueError(f"surface {key!r} must be finite, got {v!r}")
        return v

    if kind == "plane":
        a = num("angle_deg", None)
        if abs(np.cos(np.deg2rad(a))) < 0.1:
            raise ValueError("plane angle too close to vertical: the x-progress is undefined")
        task = _plane_task(
            "surface", surf.point, a, num("travel", 0.02), num("estimate_angle_deg", a - 15.0),
            **_RANDOM_DEFAULTS,
        )  # fmt: skip
    else:
        R = surf.radius
        if R <= TIP_RADIUS:
            raise ValueError("circle radius must exceed the tip radius")
        task = _circle_task(
            "surface", surf.center, R, num("start_deg", None), num("travel_deg", 40.0),
            num("estimate_radius", 1.1 * R), **_RANDOM_DEFAULTS,
        )  # fmt: skip
    if not _path_ok(task, PlanarA465Model()):
        raise ValueError(f"surface {d!r}: the path is out of reach or too close to a singularity")
    return task


class SurfaceTrackingEnv(ContactEnv):
    __doc__ = __doc__

    physics = PhysicsSettings(dt=5e-4, steps_per_control=6, gravity=(0.0, -9.81, 0.0))
    baselines = {
        "pid_local": "contactgym.controllers.surface_pid:make_pid_local",
        "adaptive": "contactgym.controllers.surface_adaptive:make_adaptive",
    }
    reset_option_keys = frozenset({"scenario", "surface"})
    max_penetration = 0.01
    camera = {"eye": (0.3, 0.3, 1.6), "target": (0.3, 0.3, 0.0), "up": (0.0, 1.0, 0.0)}
    playback_speed = 1.0

    def __init__(
        self,
        friction: float = 0.0,
        force_noise: dict | None = None,
        max_separation: float = 0.05,
        render_mode: str | None = None,
        physics: dict | None = None,
    ):
        super().__init__(render_mode=render_mode, physics=physics)
        if not (np.isfinite(friction) and friction >= 0):
            raise ValueError(f"friction must be a finite number >= 0, got {friction!r}")
        if not (np.isfinite(max_separation) and max_separation > 0):
            raise ValueError(f"max_separation must be positive, got {max_separation!r}")
        if force_noise is not None and not isinstance(force_noise, dict):
            raise ValueError(
                f"force_noise must be a dict of ForceNoise fields, got {force_noise!r}"
            )
        try:
            self.noise = ForceNoise(**(force_noise or {}))
        except TypeError as e:
            raise ValueError(f"bad force_noise {force_noise!r}: {e}") from None
        self._noisy = self.noise.active
        self.friction = float(friction)
        self.max_separation = float(max_separation)
        self.model = PlanarA465Model()
        self.action_space = torque_action_space(3)
        self.observation_space = spaces.Dict(
            {
                "q": vector_box(3),
                "dq": vector_box(3),
                "force": vector_box(2),
                "pose": vector_box(3),
                "progress_ref": vector_box(3),
                "force_ref": vector_box(2),
                "time": vector_box(1),
            }
        )
        self.task: Task | None = None
        self.episode_log: dict = {}

    # ------------------------------------------------------------------ build
    def _build(self, options):
        if "surface" in options and "scenario" in options:
            raise ValueError("give either 'scenario' or 'surface', not both")
        if "surface" in options:
            task = task_from_surface(options["surface"])
        else:
            name = options.get("scenario", "plane80")
            if name not in SCENARIOS:
                raise ValueError(f"unknown scenario {name!r}; expected one of {SCENARIOS}")
            task = (
                draw_random_task(self.np_random, self.model)
                if name == "random"
                else scenario_task(name)
            )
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
        q0 = self.model.ik(np.array([p0[0], p0[1], np.arctan2(-n0[1], -n0[0])]))
        self.robot = Robot(w, "a465_planar", q0=q0, tip_friction=1.0 if self.friction > 0 else 0.0)
        body_shape = task.surface
        if isinstance(body_shape, Circle):
            # a ball whose equator is the circle: in the plane z = 0 it is the same surface, and
            # Bullet's sphere-sphere contact is analytic (the cylinder's GJK contact gave 1e-3
            # normal noise and one-sample force spikes of ~20 N while sliding)
            body_shape = Sphere(np.array([*body_shape.center, 0.0]), body_shape.radius)
        self.body = build_surface(
            w, body_shape, TIP_RADIUS, ContactParameters(lateral_friction=self.friction), size=0.6
        )
        self.sensor = ContactSensor(w, self.robot.body, self.robot.tip_link, self.body)
        self.bias = self.noise.draw_bias(self.np_random, 2)
        # pre-load: hold the arm with the static torque that presses lambda_d(0) (Starting State)
        J_phi = n0 @ self.model.jacobian(q0)[:2]
        self.robot.set_torques(self.model.gravity(q0) - J_phi * task.force_ref(0.0)[0])
        w.step(5)
        w.time, w.physics_steps = 0.0, 0
        self._estimates = []
        self._geometry = _TrueGeometry(task)
        self._log = _Log(int(task.duration / task.control_dt) + 8)
        self._limit = self.model.torque_limit.tolist()
        self._reading = self.sensor.read()
        q, _ = self.robot.state()
        self._tau = self.robot.torques.tolist()
        self._cache_references(q, 0.0)
        self._after_step(None)

    def controller_context(self) -> dict:
        t = self.task
        return {
            "model": PlanarA465Model(),
            "dt": self.world.settings.control_dt,
            "torque_limit": self.model.torque_limit.copy(),
            "tip_radius": TIP_RADIUS,
            "start_point": t.start.copy(),  # Assumption 3.1
            "progress": t.progress,  # "x" (plane runs) or "angle" (circle runs)
            "surface_kind": t.surface.kind,  # the parametrisation is known, not its parameters
            "initial_estimate": t.estimate.copy(),  # theta_S^(0) for the adaptive law
            "known_offset": t.known_k,  # circle centre height (known, thesis 5.12)
            "delay_steps": t.delay_steps,
            "report_estimate": self._estimates.append,  # write-only: logs theta_S^ per step
        }

    # ------------------------------------------------------------------ steps
    # The hot path (once per control step) works on Python floats: the same IEEE operations as
    # the array code, without numpy's per-call cost on 2- and 3-vectors. Numpy stays where the
    # result depends on the implementation (dot products, whose BLAS kernels may fuse
    # multiply-adds), so every observed and logged number is bitwise what the array code gave.
    def _apply_action(self, a):
        a0, a1, a2 = a.tolist()
        lim = self._limit
        self._tau = [a0 * lim[0], a1 * lim[1], a2 * lim[2]]  # a * torque_limit
        self.robot.set_torques(self._tau)

    def _cache_references(self, q, t):
        """One evaluation per step of what both the observation and the log use."""
        self._x = self.model.fk(q).tolist()
        self._refs = self.task.references(t)

    def _observe(self):
        q, dq = self.robot.state()
        self._reading = self.sensor.read()
        f = self._reading.force[:2]
        if self._noisy:
            f = self.noise.apply(f, self.bias, self.np_random)
        f0, f1 = f.tolist()
        t = self.world.time
        self._cache_references(q, t)
        x, (p, dp, ddp, lam, dlam) = self._x, self._refs
        q0, q1, q2 = q.tolist()
        w0, w1, w2 = dq.tolist()
        # one fresh buffer per step, the Dict entries are views into it (ContactEnv._pack), in
        # the space's key order: dq, force, force_ref, pose, progress_ref, q, time
        return self._pack(
            (w0, w1, w2, f0, f1, lam, dlam, x[0], x[1], x[2], p, dp, ddp, q0, q1, q2, t)
        )

    def _after_step(self, obs):
        """Log the sample observed last (the true-surface errors are computed here only)."""
        x0, x1, x2 = self._x
        refs = self._refs
        xd0, xd1, e_p, e_phi, phi_true, phi_s = self._geometry.errors(x0, x1, x2, refs[0])
        r = self._reading
        lam, lam_d, in_contact, tau = r.normal_force, refs[3], r.in_contact, self._tau
        self._log.append(
            (
                self.world.time, x0, x1, x2, xd0, xd1, phi_true, e_p, e_phi, lam, lam_d,
                in_contact, phi_s, tau[0], tau[1], tau[2], r.n_points,
            )
        )  # fmt: skip
        self._last = (e_p, e_phi, lam, lam_d, in_contact, phi_s)

    def _reward(self, obs):
        e_p, e_phi, lam, lam_d, in_contact, _ = self._last
        r = (e_p / 0.01) ** 2
        r += 0.2 * (e_phi / _FIVE_DEG) ** 2
        r += ((lam - lam_d) / 10.0) ** 2
        return -r - (0.0 if in_contact else 10.0)

    def _task_done(self):
        if self._last[5] > self.max_separation:
            return True, False
        return False, self.world.time >= self.task.duration - 1e-9

    def episode_length(self) -> int:
        if self.task is None:
            raise RuntimeError("call reset() first: the episode length depends on the scenario")
        return self._steps_to(self.task.duration)

    def _contact_info(self):
        return bool(self._reading.in_contact), float(self._reading.normal_force)

    def _penetration(self):
        return float(self._reading.penetration)

    # ---------------------------------------------------------------- metrics
    def _build_episode_log(self):
        log = self._log.arrays()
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
        log = self._build_episode_log()
        self.episode_log = log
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
        complete = t[-1] >= self.task.duration - 1e-9
        m["success"] = bool(
            complete
            and not unstable
            and m["contact_losses"] == 0
            and m["force_err_final_N"] < 2.0
            and m["pos_err_final_mm"] < 2.0
        )
        return m


_FIVE_DEG = float(np.deg2rad(5.0))

#: episode-log columns: name -> column (scalar series) or slice (vector series)
_LOG_COLUMNS = {
    "t": 0, "x": slice(1, 4), "x_des": slice(4, 6), "phi_des": 6, "pos_err": 7,
    "orient_err": 8, "lam": 9, "lam_d": 10, "in_contact": 11, "phi_surface": 12,
    "tau": slice(13, 16), "n_points": 16,
}  # fmt: skip


class _Log:
    """The per-step log in one preallocated float array (one row per sample, grown by doubling
    if an episode is stepped past its planned length)."""

    width = 17

    def __init__(self, capacity: int):
        self.rows = np.empty((max(int(capacity), 1), self.width))
        self.n = 0

    def append(self, row) -> None:
        if self.n == len(self.rows):
            self.rows = np.concatenate([self.rows, np.empty_like(self.rows)])
        self.rows[self.n] = row
        self.n += 1

    def arrays(self) -> dict:
        rows = self.rows[: self.n]
        log = {k: rows[:, c].copy() for k, c in _LOG_COLUMNS.items()}
        log["in_contact"] = log["in_contact"].astype(bool)
        return log


class _TrueGeometry:
    """The true surface's errors of a tip pose, in plain-float arithmetic (env side: metrics,
    reward and the separation check only). Each value follows ``Task.desired_point``,
    ``surface.project/grad/phi``, ``np.arctan2`` and ``np.linalg.norm`` to rounding (libm's
    atan2 and unfused sums instead of numpy's; checked in the tests)."""

    def __init__(self, task: Task):
        surf = task.surface
        self.plane = surf.kind == "plane"
        self.progress_x = task.progress == "x"
        if self.plane:
            n, x0 = surf.normal, surf.point
            self.normal, self.point = n, x0
            self.n0, self.n1 = float(n[0]), float(n[1])
            self.px, self.py = float(x0[0]), float(x0[1])
            self.slope = float(n[0] / n[1])
            self.phi_true = float(np.arctan2(-n[1], -n[0]))
        else:
            self.center = surf.center
            self.cx, self.cy = float(surf.center[0]), float(surf.center[1])
            self.R = float(surf.radius)
        self.task = task

    def desired(self, p: float):
        if self.progress_x:  # plane: Task.desired_point
            return p, self.py - self.slope * (p - self.px)
        a = math.radians(math.degrees(p))  # Circle.point_at(np.rad2deg(p))
        return self.cx + self.R * math.cos(a), self.cy + self.R * math.sin(a)

    def errors(self, x0: float, x1: float, x2: float, p: float):
        """(x_d, y_d, position error, orientation error, phi_true, phi(x)) on the true surface."""
        xd0, xd1 = self.desired(p)
        e0, e1 = x0 - xd0, x1 - xd1
        e_p = math.sqrt(e0 * e0 + e1 * e1)
        if self.plane:
            phi_true = self.phi_true
            phi_s = self.n0 * (x0 - self.px) + self.n1 * (x1 - self.py)
        else:
            cx, cy, R = self.cx, self.cy, self.R
            d0, d1 = x0 - cx, x1 - cy
            dd = d0 * d0 + d1 * d1
            nrm = math.sqrt(dd)
            n0 = (cx + R * d0 / nrm - cx) / R  # grad(project(x))
            n1 = (cy + R * d1 / nrm - cy) / R
            phi_true = math.atan2(-n1, -n0)
            phi_s = dd / (2 * R) - R / 2
        de = x2 - phi_true
        e_phi = math.atan2(math.sin(de), math.cos(de))  # = np.angle(np.exp(1j de))
        return xd0, xd1, e_p, e_phi, phi_true, phi_s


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


def evaluation_cases(quick: bool = False) -> list[dict]:
    """The thesis's runs with the baseline it used, plus the random surfaces for both laws."""
    cases = [
        {"scenario": "plane60", "baseline": "pid_local"},
        {"scenario": "plane80", "baseline": "adaptive"},
        {"scenario": "circle", "baseline": "adaptive"},
    ]
    out = []
    for c in cases:
        out.append(
            {
                **c,
                "env_kwargs": {},
                "reset_options": {"scenario": c["scenario"]},
                "seeds": [0],
                "paper": THESIS[c["scenario"]],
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
    return out


# the module docstring (Gymnasium's sections) is the env's manual
SurfaceTrackingEnv.__doc__ = __doc__
