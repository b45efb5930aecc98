"""CartesianRegulation-v0: set-point regulation of the DRILL-BOT Cartesian robot (paper 002).

## Description
DRILL-BOT is a 3-DOF Cartesian (PPP) robot with z vertical (docs/papers.md A15): three lead-screw
carriages, x carrying y carrying z, the tool tip 5 cm below the z carriage. The task is to bring
the tool tip from a start point at rest to a constant set-point ``x_d`` and hold it there, the
regulation problem of paper 002 (x~ = x_d - x, eq. 20-34). The paper gives no masses, friction,
gains, set-points or results (docs/papers.md A14-A15); the robot uses our placeholder table
(:func:`contactgym.models.arms.drillbot_spec`) and the task our protocol: 0.1 m steps per
axis, 1 ms sampling, 5 s runs. The baselines are the Cartesian PD (27) and Pascal (34)
controllers with gravity and friction compensation (:mod:`contactgym.controllers.cartesian`).

## Action Space
``Box(-1, 1, (3,), float32)``: the actuator (carriage) forces of the x, y, z axes normalised by
the actuator limit 2 pi 3.18 N m / 5 mm = 3996 N per axis (``model.torque_limit``). Out-of-range
actions are clipped; NaN/inf or a wrong shape raise ``ValueError``.

## Observation Space
``Dict`` of float64 boxes:

| key | shape | unit | meaning |
|---|---|---|---|
| ``position`` | (3,) | m | tool-tip position from the encoders (quantised, see Arguments) |
| ``velocity`` | (3,) | m/s | tip velocity, filtered backward difference or exact (below) |
| ``setpoint`` | (3,) | m | the set-point x_d |
| ``time`` | (1,) | s | time since reset |

``velocity="filtered"`` (default) takes the backward difference of ``position`` through a
first-order low-pass filter, v_k = v_{k-1} + a ((p_k - p_{k-1})/T - v_{k-1}) with
a = 1 - exp(-2 pi f_c T), f_c = ``velocity_cutoff_hz`` and v_0 = 0 (the robot starts at rest);
``velocity="exact"`` gives the simulator's joint velocity mapped by J (= I).

## Rewards
Per step the sum of two terms (``info["reward_terms"]``): ``error`` = -|x_d - x| / ``error_scale``
(default 0.1 m; x the measured tip position) and ``action`` = -``action_weight`` |f / f_max|^2
(default 0.01; f the actuator force, f / f_max the clipped action).

## Starting State
The robot is at rest with its tip at ``start``. ``reset(options=...)`` accepts ``start`` and
``setpoint`` (3-vectors in the workspace, m) and ``step`` (float or 3-vector, m, default the
``step`` argument). Not given, they are drawn from ``np_random``: ``start`` uniformly in the
workspace shrunk by ``step`` and ``setpoint = start + step * s`` with random signs s in {-1, +1}
per axis; given one of them, the other is drawn the same way around it. The workspace is the
carriage box |q_i| <= 0.3 m (the URDF joint limits are 0.5 m), i.e. the tip box
x, y in [-0.3, 0.3], z in [-0.35, 0.25] m. Unknown keys or points outside it raise ``ValueError``.

## Episode End
Truncation at ``duration`` (default 5 s). Termination only when the simulation becomes unstable
(non-finite state; ``info["unstable"] = True``). ``info["is_success"]``: tip error below
``success_tolerance`` (default 0.1 mm). At the last step ``info["episode_metrics"]`` holds
``l2_index_mm`` (paper 002 eq. 44 over the episode), ``final_err_mm``, ``peak_actuator_force_N``,
``saturated_fraction`` (fraction of steps with an axis at the actuator limit),
``convergence_time_s`` (time after which the error stays below the success tolerance), ``unstable``
and ``success`` (final error below the tolerance). Registered with ``max_episode_steps=5000`` (5 s
at 1 ms); a longer ``duration`` or a shorter control period needs ``gymnasium.make(...,
max_episode_steps=N)`` with N the episode's length (or -1: no TimeLimit), else ``reset`` raises
``ValueError``; a ``TimeLimit`` cut (``gymnasium.make(..., max_episode_steps=n)``) gets
``info["episode_metrics"]`` of the episode so far.

## Arguments
``gymnasium.make("contactgym/CartesianRegulation-v0", duration=5.0, step=0.1,
success_tolerance=1e-4, error_scale=0.1, action_weight=0.01, conditions="ideal",
randomize=False, encoder_resolution=None, velocity=None, velocity_cutoff_hz=None,
coulomb_scale=None, physics=None, render_mode=None)`` (``params``: range, unit and meaning of
each; a value outside raises ``ValueError``). ``step`` is a float or a 3-vector in (0, 0.3) m per
axis. The last four are the conditions below (None: the profile's value).

### Conditions
``conditions="ideal"`` (default) or ``"hardware"`` (also the id
``contactgym/CartesianRegulationHardware-v0``) picks the profile; an explicit argument overrides
one condition, a reset option of the same name one episode's, and ``randomize=True`` draws the
conditions that have a randomize range from it (``contactgym.envs.conditions``):

{conditions}

``encoder_resolution`` is the carriage travel per encoder count, 0.005 m / 1024000 =
4.8828125e-09 m in both profiles (0: exact positions); ``velocity`` says what
``obs["velocity"]`` is (Observation Space), ``velocity_cutoff_hz`` is the filter's f_c.
``coulomb_scale`` s scales the true Coulomb friction of the plant against the
robot table, -s F_c tanh(q'/v_s) (Physics): the controllers compensate the table's F_c (s = 1),
never s, which is what the table gets wrong (docs/papers.md A18). The hardware profile draws s
per episode in [0.8, 1.2], the +-20 % of A18; the other hardware values are those of the ideal
profile, which already has paper 002's encoders (A15) and the filtered encoder difference
(A14). Paper 002's actuators are in both profiles: the 3996 N force limit (Action Space). The
paper gives no motor model, so ``motor_dynamics`` is not a condition of this env. The drawn s
is the reset's first draw from ``np_random``, so under the hardware profile a seed gives another
start and set-point than under the ideal one.

## Physics
PyBullet, dt = 0.2 ms, five physics steps per control step (control period T_s = 1 ms,
docs/papers.md A14; the plant on a finer grid than the controller, docs/papers.md C5), 10 solver
iterations, gravity (0, 0, -9.81). The URDF is generated from the DRILL-BOT table: effective axis
masses diag(20, 8, 3) kg (carriages 12, 5, 3 kg), viscous friction diag(20, 15, 10) N s/m as the
URDF joint damping (applied by PyBullet as -D q' at every physics step). The smoothed Coulomb
friction -s diag(5, 4, 3) tanh(q'/0.001) N (s = ``coulomb_scale``, 1 in the ideal profile) is
not in the URDF: the env adds it to the actuator
force at the control instant, from the joint velocity the last observation read, and holds it
with the force over the period's physics steps (a zero-order hold, like the actuator's;
re-evaluating it every physics step would cost a joint-state query per step). No contact:
the robot moves in free space (the joint limits at +-0.5 m are never reached from the workspace).

## Rendering
The three carriages and the tool (``camera``). ``playback_speed = 0.5``: slow motion x2, in the
GUI and in videos (``render_mode="rgb_array_list"``, 30 fps): a frame every 16.7 ms of
simulated time, about every 17th control step (1 ms); the 5 s episode plays in 10 s.

## Version History
* v0: initial version. Plant moved (same id) from 1 ms x 1 to 0.2 ms x 5 physics steps under the
  unchanged 1 ms control period, Coulomb friction held over the period (for throughput, README);
  figures re-measured.
* Same id, on the declarative env skeleton: every evaluation figure bitwise unchanged; unknown
  arguments raise ``ValueError`` (was ``TypeError``); reward weights are arguments with the old
  constants as defaults and ``info["reward_terms"]`` holds the terms: params
  ``error_scale``/``action_weight``; rewards may differ in the last bit (|x_d - x| by
  ``math.dist``).
* Same id, with sensing and environment conditions (``conditions="ideal" | "hardware"``, the
  Conditions table): every ideal-profile evaluation figure bitwise unchanged. The arguments
  ``encoder_resolution``, ``velocity``, ``velocity_cutoff_hz`` and ``coulomb_scale`` are now
  conditions (same names, also reset options; their defaults are the ideal profile's values);
  ``encoder_resolution=0`` turns the quantisation off (was ``None``, which now means "the
  profile's value"); the ``velocity`` choices are listed as ``'exact', 'filtered'``.
"""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass

import numpy as np

from ..metrics import convergence_time, l2_index
from ..models.arms import CartesianModel
from ..models.small import dot3
from ..sim import FilteredDifference, PhysicsSettings, Robot, quantise
from .base import ContactEnv, torque_action_space
from .conditions import CATALOGUE, Condition, Range, condition_table_md
from .schema import Column, ControllerContext, Field, Param

#: 1024000 encoder counts per revolution through a 5 mm lead (docs/papers.md A15), m per count
ENCODER_RESOLUTION = 0.005 / 1024000
#: carriage box |q_i| <= this (m)
JOINT_RANGE = 0.3
#: observation bound of the velocity (m/s): above what full force can reach inside the 1 m stroke
MAX_SPEED = 100.0
#: the axes x, y, z, which are the joints 1-3 (J = I)
AXES = range(3)

_PD = "contactgym.controllers.cartesian"

#: the sensing and friction conditions (module docstring, Conditions)
CONDITIONS = (
    Condition(
        "encoder_resolution",
        ENCODER_RESOLUTION,
        ENCODER_RESOLUTION,
        source="paper 002: HP encoders of 1024000 counts per revolution, 5 mm lead "
        "(docs/papers.md A15)",
        param=dataclasses.replace(CATALOGUE["encoder_resolution"], unit="m"),  # prismatic joints
    ),
    Condition(
        "velocity",
        "filtered",
        "filtered",
        source="paper 002 does not say how it measured the velocity: the encoder difference "
        "through a low-pass (docs/papers.md A14)",
    ),
    Condition(
        "velocity_cutoff_hz",
        100.0,
        100.0,
        source="assumption: 100 Hz, a tenth of the 1 kHz sampling (docs/papers.md A14)",
    ),
    Condition(
        "coulomb_scale",
        1.0,
        Range(0.8, 1.2),
        randomize=Range(0.8, 1.2),
        source="true Coulomb friction +-20 % off the compensated model (docs/papers.md A18)",
        param=Param(
            "coulomb_scale",
            1.0,
            low=0.0,
            doc="true Coulomb friction / the robot table's (the controllers keep the table)",
        ),
    ),
)

__doc__ = __doc__.replace("{conditions}", condition_table_md(CONDITIONS))


@dataclass(frozen=True)
class CartesianRegulationContext(ControllerContext):
    """What a baseline of CartesianRegulation-v0 knows (besides ``dt``, ``torque_limit``, the
    actuator force limit per axis, N, and ``conditions``, the nominal conditions): the robot's
    model, whose Coulomb friction is the table's, never the episode's ``coulomb_scale``."""

    #: DRILL-BOT's model: J = I, constant M and g, the friction table of docs/papers.md A15
    model: CartesianModel
    #: what ``obs["velocity"]`` is: "filtered" (encoder difference, low-pass) or "exact" (the
    #: nominal ``velocity`` condition, ``conditions.velocity``)
    velocity_source: str
    #: the largest per-axis distance between start and set-point of the task (m)
    largest_step: float


def _step_param(doc: str) -> Param:
    return Param(
        "step",
        0.1,
        kind="vector",
        size=3,
        broadcast=True,
        low=0.0,
        high=JOINT_RANGE,
        open_low=True,
        open_high=True,
        unit="m",
        doc=doc,
    )


def _point_param(name: str, doc: str) -> Param:
    return Param(name, None, kind="vector", size=3, unit="m", doc=doc)


class CartesianRegulationEnv(ContactEnv):
    __doc__ = __doc__

    physics = PhysicsSettings(dt=2e-4, steps_per_control=5, gravity=(0.0, 0.0, -9.81))
    action_floats = True  # the laws run on floats: _apply_action takes the action's floats
    baselines = {
        "pd": f"{_PD}:make_pd",
        "pascal": f"{_PD}:make_pascal",
        "pascal_j2": f"{_PD}:make_pascal_j2",
        "pascal_j3": f"{_PD}:make_pascal_j3",
        "pascal_peak": f"{_PD}:make_pascal_peak",
        "pascal_peak_j2": f"{_PD}:make_pascal_peak_j2",
        "pascal_peak_j3": f"{_PD}:make_pascal_peak_j3",
        "pd_tuned": f"{_PD}:make_pd_tuned",
        "pascal_peak_tuned": f"{_PD}:make_pascal_peak_tuned",
    }
    camera = {"eye": (0.45, -0.45, 0.2), "target": (0.0, 0.0, -0.05), "up": (0.0, 0.0, 1.0)}
    playback_speed = 0.5
    condition_table = CONDITIONS

    params = (
        Param("duration", 5.0, low=0.0, open_low=True, unit="s", doc="episode length"),
        _step_param("per-axis distance between start and set-point (fits the workspace)"),
        Param(
            "success_tolerance",
            1e-4,
            low=0.0,
            open_low=True,
            unit="m",
            doc="tip error below which the task counts as done",
        ),
        Param(
            "error_scale",
            0.1,
            low=0.0,
            open_low=True,
            unit="m",
            doc="tip error that costs 1 per step (reward term 'error')",
        ),
        Param("action_weight", 0.01, low=0.0, doc="weight of |f / f_max|^2 (term 'action')"),
    )
    reset_options = (
        _point_param("start", "tip position at rest at reset (in the workspace)"),
        _point_param("setpoint", "the set-point x_d (in the workspace)"),
        _step_param("per-axis step of the drawn point (default: the 'step' argument)"),
    )
    observation_fields = (
        Field(
            "position",
            3,
            "m",
            "tool-tip position from the encoders (quantised)",
            low=lambda env: -env.model.fk(np.ones(3)),
            high=lambda env: env.model.fk(np.ones(3)),
        ),
        Field(
            "velocity", 3, "m/s", "tip velocity, filtered or exact", low=-MAX_SPEED, high=MAX_SPEED
        ),
        Field(
            "setpoint",
            3,
            "m",
            "the set-point x_d",
            low=lambda env: env.workspace_low,
            high=lambda env: env.workspace_high,
        ),
        Field("time", 1, "s", "time since reset", low=0.0, high=1e6),
    )
    log_columns = (
        Column("t", (), "s", "time"),
        Column("position", (3,), "m", "true tip position"),
        Column("velocity", (3,), "m/s", "observed tip velocity"),
        Column("velocity_true", (3,), "m/s", "true tip velocity"),
        Column("force", (3,), "N", "actuator force (before friction)"),
        Column("saturated", (), "", "some axis at the actuator limit", bool),
    )

    def _setup(self) -> None:
        p = self.params
        self.model = m = CartesianModel()
        self.force_limit = m.torque_limit.copy()
        self.workspace_low = m.fk(-JOINT_RANGE * np.ones(3))
        self.workspace_high = m.fk(JOINT_RANGE * np.ones(3))
        self.step_size = np.broadcast_to(np.asarray(p.step, float), (3,)).copy()
        self.action_space = torque_action_space(3)
        self.robot = None
        # the hot path's constants as Python floats (see the note above _build); params read
        # once here (each self.params.<name> is a lookup through __getattr__)
        self._base = np.asarray(m.base_xyz, float).tolist()
        self._tip = m.tip_offset.tolist()
        self._limit = self.force_limit.tolist()
        self._coulomb_velocity = m.coulomb_velocity
        self._period = self.settings.control_dt
        self._error_scale, self._action_weight = p.error_scale, p.action_weight
        self._tolerance = p.success_tolerance

    # ------------------------------------------------------------------ options
    def _check_in_workspace(self, name: str, point: np.ndarray) -> None:
        eps = 1e-12
        if np.any(point < self.workspace_low - eps) or np.any(point > self.workspace_high + eps):
            raise ValueError(
                f"reset option {name!r} must be a point of the workspace "
                f"[{self.workspace_low.tolist()}, {self.workspace_high.tolist()}] m, "
                f"got {point.tolist()}"
            )

    def _draw_around(self, centre, step) -> np.ndarray:
        """centre + step * s with random signs, keeping the point in the workspace."""
        signs = np.where(self.np_random.random(3) < 0.5, -1.0, 1.0)
        out = centre + step * signs
        flip = (out < self.workspace_low) | (out > self.workspace_high)
        out[flip] = centre[flip] - step[flip] * signs[flip]
        if np.any(out < self.workspace_low) or np.any(out > self.workspace_high):
            raise ValueError(
                f"no point at a {step.tolist()} m step from {centre.tolist()} fits in the "
                "workspace; give both start and setpoint"
            )
        return out

    def _task_points(self, options) -> tuple[np.ndarray, np.ndarray]:
        step = options.get("step", self.step_size)
        start, goal = options.get("start"), options.get("setpoint")
        for name, point in (("start", start), ("setpoint", goal)):
            if point is not None:
                self._check_in_workspace(name, point)
        if start is None and goal is None:
            low, high = self.workspace_low + step, self.workspace_high - step
            start = low + (high - low) * self.np_random.random(3)
        if goal is None:
            goal = self._draw_around(start, step)
        elif start is None:
            start = self._draw_around(goal, step)
        return start, goal

    # -------------------------------------------------------------------- hooks
    # The hot path (one call each per control step) computes each law once, per axis (``for i in
    # AXES``), on lists of Python floats: the same IEEE operations as numpy's on 3-vectors, in the
    # same order, without the per-call overhead of ufuncs, so every number is bitwise what the
    # vectorised form gives. math.tanh (libm's) is the plant's Coulomb law, as it always was;
    # |x_d - x| is math.dist (one C call; it rounds once, not after each square as a sum would).
    def _build(self, options: dict) -> None:
        start, goal = self._task_points(options)
        self.setpoint = goal
        self._start = start
        self._setpoint = goal.tolist()
        self.robot = Robot(self.world, "drillbot", q0=self.model.ik(start))
        self._force = [0.0, 0.0, 0.0]
        self._saturated = False
        c = self.conditions  # this episode's (the hardware profile draws coulomb_scale)
        self._coulomb_gains = (-c.coulomb_scale * self.model.coulomb).tolist()  # -s F_c
        self._resolution = c.encoder_resolution
        self._exact_velocity = c.velocity == "exact"
        # the encoder difference through a first-order low-pass at f_c, started at rest by the
        # first _observe (v_0 = 0)
        self._velocity_filter = FilteredDifference(self._period, c.velocity_cutoff_hz)
        self._observed_at = None  # physics step of the last filter update

    def coulomb_friction(self, dq) -> list:
        """The true smoothed Coulomb force on the carriages, -s F_c tanh(q'/v_s) (N, three
        floats; F_c, v_s of docs/papers.md A15, s this episode's ``coulomb_scale``, A18)."""
        g, v_s = self._coulomb_gains, self._coulomb_velocity
        return [g[i] * math.tanh(dq[i] / v_s) for i in AXES]

    def _apply_action(self, a: list) -> None:
        limit = self._limit
        self._force = f = [a[i] * limit[i] for i in AXES]  # the actuator forces f = a f_max
        self._saturated = max(map(abs, a)) >= 1.0  # some axis at its limit (a is clipped)
        # + Coulomb friction at the joint velocity of the control instant (read by the last
        # observation), held with the force over the period's physics steps
        c = self.coulomb_friction(self._dq)
        self.robot.set_torques([f[i] + c[i] for i in AXES])

    def _fk(self, q: list) -> list:
        """The tip position x = (base + q) + tip offset (CartesianModel.fk on floats)."""
        b, t = self._base, self._tip
        return [(b[i] + q[i]) + t[i] for i in AXES]

    def _observe(self) -> dict:
        q, dq = self.robot.state_lists()
        self._dq = dq  # the joint velocity of the control instant, for the Coulomb friction
        # the tip position from the encoders: fk of the joint positions quantised to
        # encoder_resolution (round half to even; NaN/inf pass: a blow-up, ended unread)
        self._position = position = self._fk(quantise(q, self._resolution))
        steps, filtered = self.world.physics_steps, self._velocity_filter
        if steps != self._observed_at:  # once per control step
            if self._observed_at is None:
                filtered.reset(position)  # v_0 = 0: the robot starts at rest
            else:
                # v_k = v_{k-1} + a ((p_k - p_{k-1}) / T - v_{k-1}), a = 1 - exp(-2 pi f_c T)
                filtered.update(position)
            self._observed_at = steps
        # J = I for DRILL-BOT: the tip velocity is the joint velocity
        self._true_position, self._true_velocity = self._fk(q), dq
        v = self._obs_velocity = dq if self._exact_velocity else filtered.velocity
        return {
            "position": position,
            "velocity": v,
            "setpoint": self._setpoint,
            "time": self.world.time,
        }

    def _after_step(self, obs: dict) -> None:
        self.log.append(
            t=self.world.time,
            position=self._true_position,
            velocity=self._obs_velocity,
            velocity_true=self._true_velocity,
            force=self._force,  # a fresh list each step, never mutated
            saturated=self._saturated,
        )

    def _reward_terms(self, obs: dict) -> dict:
        # |x_d - x| with x the measured tip position (obs["position"]); u = f / f_max the
        # actuator force normalised by its limit (the clipped action)
        f, limit = self._force, self._limit
        u = [f[i] / limit[i] for i in AXES]
        return {
            "error": -math.dist(self._setpoint, self._position) / self._error_scale,
            "action": -self._action_weight * dot3(u, u),  # |u|^2
        }

    def _is_success(self) -> bool:
        return math.dist(self._setpoint, self._true_position) < self._tolerance

    def _episode_metrics(self, unstable: bool) -> dict:
        log = self.episode_log
        err = np.linalg.norm(log["error"], axis=1) if len(log["t"]) else np.zeros(0)
        final = float(err[-1]) if err.size else float("nan")
        tolerance = self.params.success_tolerance
        return {
            "l2_index_mm": 1e3 * l2_index(log["error"], self.settings.control_dt),  # (44)
            "final_err_mm": 1e3 * final,
            "peak_actuator_force_N": float(np.max(np.abs(log["force"]))) if err.size else 0.0,
            "saturated_fraction": float(np.mean(log["saturated"])) if err.size else 0.0,
            "convergence_time_s": (
                convergence_time(log["t"], err, tolerance) if err.size else np.inf
            ),
            "unstable": bool(unstable),
            "success": bool((not unstable) and final < tolerance),
        }

    def controller_context(self) -> CartesianRegulationContext:
        return CartesianRegulationContext(
            dt=self.settings.control_dt,
            torque_limit=self.force_limit.copy(),
            model=self.model,
            velocity_source=self.nominal_conditions.velocity,
            largest_step=float(np.max(self.step_size)),
            conditions=self.nominal_conditions,
        )

    def _derived_log(self, arrays: dict) -> dict:
        """Adds to the logged columns: error (set-point - tip) (N, 3), l2_running_mm (N,) (44)
        as a running value, setpoint (3,), start (3,) and the episode's coulomb_scale ()."""
        setpoint = np.asarray(getattr(self, "setpoint", np.zeros(3)), float)
        arrays["error"] = error = setpoint - arrays["position"]
        n = len(error)
        if n:
            e2 = np.cumsum(np.sum(error**2, axis=1))
            arrays["l2_running_mm"] = 1e3 * np.sqrt(e2 / np.arange(1, n + 1))  # (44), running
        else:
            arrays["l2_running_mm"] = np.zeros(0)
        arrays["setpoint"] = setpoint
        arrays["start"] = np.asarray(getattr(self, "_start", np.zeros(3)), float)
        arrays["coulomb_scale"] = np.asarray(self.conditions.coulomb_scale, float)
        return arrays


# ------------------------------------------------------------------------ evaluation
#: the largest step of the protocol: 0.1 m on every axis at once, from the workspace centre
LARGEST_STEP = {"start": [-0.05, -0.05, -0.1], "setpoint": [0.05, 0.05, 0.0]}


def evaluation_cases(quick: bool = False) -> list[dict]:
    """Paper 002's only claim, L2(Pascal) < L2(PD) (Fig. 6), under the fair protocols of
    docs/papers.md A16: equal gains (equal linearisation, SI units) and equal peak actuator force
    for the largest step;
    plus both laws with equally tuned damping, 20 random starts per law, and the true Coulomb
    friction +-20 % off the model the controllers compensate (docs/papers.md A18); on the
    hardware profile (``"conditions": "hardware"``), the random starts with that mismatch drawn
    per episode."""
    claim = {"l2_index_mm": "L2(Pascal) < L2(PD)"}
    env_kwargs = {"duration": 2.0} if quick else {}
    cases = []
    for scenario, names in (
        ("largest_step/equal_gains", ("pd", "pascal", "pascal_j2", "pascal_j3")),
        (
            "largest_step/equal_peak_force",
            ("pd", "pascal_peak", "pascal_peak_j2", "pascal_peak_j3"),
        ),
        ("largest_step/equal_peak_force_tuned_damping", ("pd_tuned", "pascal_peak_tuned")),
    ):
        for name in names:
            cases.append(
                {
                    "scenario": scenario,
                    "baseline": name,
                    "env_kwargs": dict(env_kwargs),
                    "reset_options": dict(LARGEST_STEP),
                    "seeds": [0],
                    "paper": claim,
                }
            )
    seeds = list(range(3)) if quick else list(range(20))
    for name in ("pd", "pascal"):
        cases.append(
            {
                "scenario": "random_starts",
                "baseline": name,
                "env_kwargs": dict(env_kwargs),
                "reset_options": {},
                "seeds": seeds,
                "paper": {"final_err_mm": "regulates (no number given)"},
            }
        )
    for scale in (0.8, 1.2):
        for name in ("pd", "pascal"):
            cases.append(
                {
                    "scenario": f"coulomb_mismatch/true_x{scale}",
                    "baseline": name,
                    "env_kwargs": {**env_kwargs, "coulomb_scale": scale},
                    "reset_options": {},
                    "seeds": seeds[:1] if quick else seeds[:5],
                    "paper": {"final_err_mm": "not in the paper (docs/papers.md A18 option)"},
                }
            )
    # the hardware profile: the random starts with the Coulomb mismatch drawn per episode
    for name in ("pd", "pascal"):
        cases.append(
            {
                "scenario": "random_starts",
                "baseline": name,
                "conditions": "hardware",
                "env_kwargs": dict(env_kwargs),
                "reset_options": {},
                "seeds": [0] if quick else [0, 1, 2],
                "paper": {"final_err_mm": "not in the paper (ours: < 0.5 mm, A18's +-20 %)"},
            }
        )
    return cases


def robustness_cases() -> list[dict]:
    """None: the sweep's axes are a force sensor's noise and a contact's friction, and DRILL-BOT
    regulates in free space with no force sensor (the Coulomb mismatch of the carriages is a
    condition of its own, swept by the hardware profile's draws)."""
    return []


# the module docstring (Gymnasium's sections) is the env's manual
CartesianRegulationEnv.__doc__ = __doc__
