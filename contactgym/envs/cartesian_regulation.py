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
``-|x_d - x| / 0.1 m - 0.01 |a|^2`` per step (x the measured tip position, a the action).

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
``gymnasium.make("contactgym/CartesianRegulation-v0", duration=5.0, velocity="filtered",
velocity_cutoff_hz=100.0, encoder_resolution=ENCODER_RESOLUTION, step=0.1,
success_tolerance=1e-4, coulomb_scale=1.0, physics=None, render_mode=None)``.
``coulomb_scale`` scales the true Coulomb friction against the table (the controllers keep the
nominal model: the +-20 % mismatch of docs/papers.md A18). ``encoder_resolution=None`` turns the
quantisation off.

## Physics
PyBullet, dt = 0.2 ms, five physics steps per control step (control period T_s = 1 ms,
docs/papers.md A14; the plant on a finer grid than the controller, docs/papers.md C5), 10 solver
iterations, gravity (0, 0, -9.81). The URDF is generated from the DRILL-BOT table: effective axis
masses diag(20, 8, 3) kg (carriages 12, 5, 3 kg), viscous friction diag(20, 15, 10) N s/m as the
URDF joint damping (applied by PyBullet as -D q' at every physics step). The smoothed Coulomb
friction -diag(5, 4, 3) tanh(q'/0.001) N is not in the URDF: the env adds it to the actuator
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
"""

from __future__ import annotations

import math

import numpy as np
from gymnasium import spaces

from ..metrics import convergence_time, l2_index
from ..models.arms import CartesianModel
from ..sim import PhysicsSettings, Robot
from .base import ContactEnv, torque_action_space, vector_box

#: 1024000 encoder counts per revolution through a 5 mm lead (docs/papers.md A15), m per count
ENCODER_RESOLUTION = 0.005 / 1024000
#: carriage box |q_i| <= this (m)
JOINT_RANGE = 0.3
#: observation bound of the velocity (m/s): above what full force can reach inside the 1 m stroke
MAX_SPEED = 100.0

_PD = "contactgym.controllers.cartesian"


class CartesianRegulationEnv(ContactEnv):
    __doc__ = __doc__

    physics = PhysicsSettings(dt=2e-4, steps_per_control=5, gravity=(0.0, 0.0, -9.81))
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
    reset_option_keys = frozenset({"start", "setpoint", "step"})
    camera = {"eye": (0.45, -0.45, 0.2), "target": (0.0, 0.0, -0.05), "up": (0.0, 0.0, 1.0)}
    playback_speed = 0.5

    def __init__(
        self,
        render_mode: str | None = None,
        physics: dict | None = None,
        duration: float = 5.0,
        velocity: str = "filtered",
        velocity_cutoff_hz: float = 100.0,
        encoder_resolution: float | None = ENCODER_RESOLUTION,
        step: float = 0.1,
        success_tolerance: float = 1e-4,
        coulomb_scale: float = 1.0,
    ):
        super().__init__(render_mode=render_mode, physics=physics)
        self.duration = _positive("duration", duration)
        if velocity not in ("filtered", "exact"):
            raise ValueError(f"velocity must be 'filtered' or 'exact', got {velocity!r}")
        self.velocity_source = velocity
        self.velocity_cutoff_hz = _positive("velocity_cutoff_hz", velocity_cutoff_hz)
        if encoder_resolution is not None:
            encoder_resolution = _positive("encoder_resolution", encoder_resolution)
        self.encoder_resolution = encoder_resolution
        self.step_size = self._check_step(step)
        self.success_tolerance = _positive("success_tolerance", success_tolerance)
        if not (np.isfinite(coulomb_scale) and coulomb_scale >= 0):
            raise ValueError(f"coulomb_scale must be finite and >= 0, got {coulomb_scale!r}")
        self.coulomb_scale = float(coulomb_scale)

        self.model = CartesianModel()
        self.force_limit = self.model.torque_limit.copy()
        self.workspace_low = self.model.fk(-JOINT_RANGE * np.ones(3))
        self.workspace_high = self.model.fk(JOINT_RANGE * np.ones(3))
        T = self.settings.control_dt
        self._alpha = 1.0 - np.exp(-2.0 * np.pi * self.velocity_cutoff_hz * T)

        self.action_space = torque_action_space(3)
        big = self.model.fk(np.full(3, 1.0))
        self.observation_space = spaces.Dict(
            {
                "position": vector_box(3, -big, big),
                "velocity": vector_box(3, -MAX_SPEED, MAX_SPEED),
                "setpoint": vector_box(3, self.workspace_low, self.workspace_high),
                "time": vector_box(1, 0.0, 1e6),
            }
        )
        self.robot = None
        self._rows: list = []
        # constants of the hot path (Python floats: see the note above _build)
        m = self.model
        self._base = np.asarray(m.base_xyz, float).tolist()
        self._tip = m.tip_offset.tolist()
        self._limit = self.force_limit.tolist()
        self._coulomb_gain = -self.coulomb_scale * m.coulomb  # -F_c (scaled), see coulomb_friction
        self._coulomb_velocity = m.coulomb_velocity
        self._coulomb_gains = self._coulomb_gain.tolist()
        self._time_limit = self.duration - 1e-9

    # ------------------------------------------------------------------ options
    @staticmethod
    def _check_step(step) -> np.ndarray:
        try:
            s = np.broadcast_to(np.asarray(step, dtype=float), (3,)).copy()
        except (TypeError, ValueError):
            raise ValueError(f"step must be a positive float or a 3-vector, got {step!r}") from None
        if np.any(~np.isfinite(s)) or np.any(s <= 0) or np.any(s >= JOINT_RANGE):
            raise ValueError(
                f"step must be in (0, {JOINT_RANGE}) m per axis (so that start and set-point fit "
                f"in the workspace), got {step!r}"
            )
        return s

    def _check_point(self, name, value) -> np.ndarray:
        try:
            p = np.asarray(value, dtype=float)
        except (TypeError, ValueError):
            raise ValueError(f"{name} must be a 3-vector of floats, got {value!r}") from None
        if p.shape != (3,) or not np.all(np.isfinite(p)):
            raise ValueError(f"{name} must be a finite 3-vector (m), got {value!r}")
        eps = 1e-12
        if np.any(p < self.workspace_low - eps) or np.any(p > self.workspace_high + eps):
            raise ValueError(
                f"{name} {p.tolist()} is outside the workspace "
                f"[{self.workspace_low.tolist()}, {self.workspace_high.tolist()}] m"
            )
        return p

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
        step = self._check_step(options["step"]) if "step" in options else self.step_size
        start = self._check_point("start", options["start"]) if "start" in options else None
        goal = self._check_point("setpoint", options["setpoint"]) if "setpoint" in options else None
        if start is None and goal is None:
            low, high = self.workspace_low + step, self.workspace_high - step
            start = low + (high - low) * self.np_random.random(3)
        if goal is None:
            goal = self._draw_around(start, step)
        elif start is None:
            start = self._draw_around(goal, step)
        return start, goal

    # -------------------------------------------------------------------- hooks
    # The hot path (one call each per control step) works on Python floats for + - * / (the same
    # IEEE operations as numpy's, without the per-call overhead of ufuncs on 3-vectors) and keeps
    # numpy where the result depends on the implementation: np.tanh (SIMD, not libm's tanh) and
    # ndarray.dot (BLAS) for the norms, so every number is bitwise what the vectorised form gave.
    def _build(self, options: dict) -> None:
        start, goal = self._task_points(options)
        self.setpoint = goal
        self._setpoint = goal.tolist()
        self._force = [0.0, 0.0, 0.0]
        self._saturated = False
        self.robot = Robot(self.world, "drillbot", q0=self.model.ik(start))
        q, self._dq = self.robot.state_lists()  # joint velocity at the control instant
        self._last_position = self._measure(q)
        self._velocity = [0.0, 0.0, 0.0]
        self._observed_at = self.world.physics_steps
        #: one tuple per control step: (t, true position, observed velocity, true velocity, force,
        #: saturated); turned into arrays by :attr:`episode_log`
        self._rows: list = []
        self._start = start

    def coulomb_friction(self, dq) -> np.ndarray:
        """The true smoothed Coulomb force on the carriages, -F_c tanh(q'/v_s) (N)."""
        return self._coulomb_gain * np.tanh(np.asarray(dq) / self._coulomb_velocity)

    def _apply_action(self, action: np.ndarray) -> None:
        a = action.tolist()
        lim = self._limit
        f = self._force = [a[0] * lim[0], a[1] * lim[1], a[2] * lim[2]]
        self._saturated = max(a) >= 1.0 or min(a) <= -1.0  # some |a_i| >= 1 (a is finite)
        # actuator force + Coulomb friction at the joint velocity of the control instant (read
        # by the last observation), held with the force over the period's physics steps
        v_s, (d0, d1, d2) = self._coulomb_velocity, self._dq
        th0, th1, th2 = math.tanh(d0 / v_s), math.tanh(d1 / v_s), math.tanh(d2 / v_s)
        g = self._coulomb_gains
        self.robot.set_torques((f[0] + g[0] * th0, f[1] + g[1] * th1, f[2] + g[2] * th2))

    def _measure(self, q: list) -> list:
        """Encoder reading (quantised joint position, round half to even) -> tip position."""
        r = self.encoder_resolution
        if r is not None:
            try:
                q = [round(q[0] / r) * r, round(q[1] / r) * r, round(q[2] / r) * r]
            except (ValueError, OverflowError):  # NaN/inf of a blown-up state: numpy passes them
                q = (np.round(np.array(q) / r) * r).tolist()
        return self._fk(q)

    def _fk(self, q: list) -> list:
        b, t = self._base, self._tip  # CartesianModel.fk: (base + q) + tip offset
        return [(b[0] + q[0]) + t[0], (b[1] + q[1]) + t[1], (b[2] + q[2]) + t[2]]

    def _observe(self) -> dict:
        ql, dq = self.robot.state_lists()
        steps = self.world.physics_steps
        self._dq = dq
        position = self._measure(ql)
        if steps != self._observed_at:
            # (backward difference) -> first-order low-pass filter, once per control step
            T, a, v, p0 = self.settings.control_dt, self._alpha, self._velocity, self._last_position
            self._velocity = [
                v[0] + a * ((position[0] - p0[0]) / T - v[0]),
                v[1] + a * ((position[1] - p0[1]) / T - v[1]),
                v[2] + a * ((position[2] - p0[2]) / T - v[2]),
            ]
            self._last_position = position
            self._observed_at = steps
        # J = I for DRILL-BOT: the tip velocity is the joint velocity
        self._true_position, self._true_velocity = self._fk(ql), dq
        v = self._obs_velocity = (
            self._true_velocity if self.velocity_source == "exact" else self._velocity
        )
        s = self._setpoint
        # one fresh buffer per step, the Dict entries are views into it (ContactEnv._pack), in the
        # space's key order: position, setpoint, time, velocity (dq is kept for the friction)
        return self._pack((*position, s[0], s[1], s[2], self.world.time, v[0], v[1], v[2]))

    def _after_step(self, obs: dict) -> None:
        self._rows.append(
            (
                self.world.time,
                self._true_position,
                self._obs_velocity,
                self._true_velocity,
                self._force,  # a fresh list each step, never mutated
                self._saturated,
            )
        )

    def _reward(self, obs: dict) -> float:
        s, p = self._setpoint, self._last_position  # obs["setpoint"], obs["position"]
        e0, e1, e2 = s[0] - p[0], s[1] - p[1], s[2] - p[2]
        f, lim = self._force, self._limit
        u0, u1, u2 = f[0] / lim[0], f[1] / lim[1], f[2] / lim[2]
        return -math.sqrt(e0 * e0 + e1 * e1 + e2 * e2) / 0.1 - 0.01 * (u0 * u0 + u1 * u1 + u2 * u2)

    def _task_done(self) -> tuple[bool, bool]:
        return False, self.world.time >= self._time_limit

    def episode_length(self) -> int:
        return self._steps_to(self.duration)

    def _is_success(self) -> bool:
        s, p = self._setpoint, self._true_position
        e0, e1, e2 = s[0] - p[0], s[1] - p[1], s[2] - p[2]
        return math.sqrt(e0 * e0 + e1 * e1 + e2 * e2) < self.success_tolerance

    def _episode_metrics(self, unstable: bool) -> dict:
        log = self.episode_log
        err = np.linalg.norm(log["error"], axis=1) if len(log["t"]) else np.zeros(0)
        final = float(err[-1]) if err.size else float("nan")
        return {
            "l2_index_mm": 1e3 * l2_index(log["error"], self.settings.control_dt),
            "final_err_mm": 1e3 * final,
            "peak_actuator_force_N": float(np.max(np.abs(log["force"]))) if err.size else 0.0,
            "saturated_fraction": float(np.mean(log["saturated"])) if err.size else 0.0,
            "convergence_time_s": (
                convergence_time(log["t"], err, self.success_tolerance) if err.size else np.inf
            ),
            "unstable": bool(unstable),
            "success": bool((not unstable) and final < self.success_tolerance),
        }

    def controller_context(self) -> dict:
        return {
            "model": self.model,
            "dt": self.settings.control_dt,
            "torque_limit": self.force_limit.copy(),
            "velocity_source": self.velocity_source,
            "largest_step": float(np.max(self.step_size)),
        }

    @property
    def episode_log(self) -> dict:
        """Arrays over the control steps: t (N,), position, error (set-point - tip), velocity
        (observed), velocity_true, force (actuator) (N, 3), saturated (N,), l2_running_mm (N,)
        (eq. 44 as a running value), setpoint (3,), start (3,)."""
        rows = self._rows
        n = len(rows)
        columns = list(zip(*rows, strict=True)) if n else [()] * 6

        def vectors(i):
            return np.array(columns[i], dtype=float).reshape(n, 3)

        setpoint = np.asarray(getattr(self, "setpoint", np.zeros(3)), float)
        position = vectors(1)
        out = {
            "t": np.array(columns[0], dtype=float),
            "position": position,
            "error": setpoint - position,
            "velocity": vectors(2),
            "velocity_true": vectors(3),
            "force": vectors(4),
            "saturated": np.array(columns[5], dtype=bool),
        }
        if n:
            e2 = np.cumsum(np.sum(out["error"] ** 2, axis=1))
            out["l2_running_mm"] = 1e3 * np.sqrt(e2 / np.arange(1, n + 1))  # (44), running
        else:
            out["l2_running_mm"] = np.zeros(0)
        out["setpoint"] = setpoint
        out["start"] = np.asarray(getattr(self, "_start", np.zeros(3)), float)
        return out


def _positive(name, value) -> float:
    try:
        v = float(value)
    except (TypeError, ValueError):
        raise ValueError(f"{name} must be a positive number, got {value!r}") from None
    if not (np.isfinite(v) and v > 0):
        raise ValueError(f"{name} must be positive and finite, got {value!r}")
    return v


# ------------------------------------------------------------------------ evaluation
#: the largest step of the protocol: 0.1 m on every axis at once, from the workspace centre
LARGEST_STEP = {"start": [-0.05, -0.05, -0.1], "setpoint": [0.05, 0.05, 0.0]}


def evaluation_cases(quick: bool = False) -> list[dict]:
    """Paper 002's only claim, L2(Pascal) < L2(PD) (Fig. 6), under the fair protocols of
    docs/papers.md A16: equal gains (equal linearisation, SI units) and equal peak actuator force
    for the largest step;
    plus both laws with equally tuned damping, 20 random starts per law, and the true Coulomb
    friction +-20 % off the model the controllers compensate (docs/papers.md A18)."""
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
    return cases


# the module docstring (Gymnasium's sections) is the env's manual
CartesianRegulationEnv.__doc__ = __doc__
