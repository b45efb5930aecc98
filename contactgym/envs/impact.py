"""Impact-v0 and ArmImpact-v0: impedance control through a stiff impact (paper 003, Zotovic &
Valera 2009), on a compliant wall simulated by PyBullet's global CFM/ERP spring-damper.

Both envs start at the instant of impact (the tip touches the wall at t = 0 moving into it at v0)
and run for ``duration`` seconds. The task is to bring the normal contact force to the reference
ff quickly, with a low peak and without bouncing. See the class docstrings.
"""

from __future__ import annotations

import math
import textwrap
from dataclasses import dataclass

import numpy as np

from ..models.arms import PlanarA465Model, SliderModel
from ..models.constraints import Plane
from ..models.impact import Wall, impact_metrics, impedance_response
from ..models.plants import PlanarArmPlant, SliderPlant
from ..sim import (
    ContactParameters,
    ContactSensor,
    ForceNoise,
    PhysicsSettings,
    Robot,
    build_surface,
)
from .base import ContactEnv, torque_action_space
from .conditions import Condition, Range, condition_table_md
from .schema import Column, ControllerContext, Field, Param

#: where the baselines are: the impedance law of paper 003, one named factory per gain set
_IMPEDANCE = "contactgym.controllers.impedance:"

#: nominal environment of paper 003 (docs/papers.md A23); ff is the one task parameter
NOMINAL = {"K_e": 1.0e6, "B_e": 10.0, "v0": 0.1, "x_e": 0.0, "ff": 100.0}
#: the documented randomisation ranges of the wall (ours): ``randomize`` draws from them
RANDOM_RANGES = {
    "K_e": Range(1.0e4, 1.0e6, log=True),  # N/m
    "B_e": Range(1.0, 100.0, log=True),  # N s/m
    "v0": Range(0.05, 0.2),  # m/s
    "x_e": Range(-0.01, 0.01),  # m: the wall position (the tip starts touching it)
}

#: the episode's wall and impact: conditions of their own (the environment, unknown to the
#: controller), drawn in this order where ``randomize`` is set
_WALL_PARAMS = {
    "K_e": Param("K_e", NOMINAL["K_e"], low=1e3, high=1e8, unit="N/m", doc="wall stiffness"),
    "B_e": Param(
        "B_e",
        NOMINAL["B_e"],
        low=0.1,
        high=1e4,
        unit="N s/m",
        doc="wall damping (the global CFM is 1/B_e)",
    ),
    "v0": Param(
        "v0", NOMINAL["v0"], low=0.0, high=2.0, open_low=True, unit="m/s", doc="impact velocity"
    ),
    "x_e": Param("x_e", NOMINAL["x_e"], low=-0.1, high=0.1, unit="m", doc="wall position"),
}

#: the conditions of both impact envs (contactgym.envs.conditions; docs/conditions/impact.md)
CONDITIONS = (
    Condition(
        "K_e",
        NOMINAL["K_e"],
        RANDOM_RANGES["K_e"],
        RANDOM_RANGES["K_e"],
        "assumption: a real wall's stiffness is not known, only a range; the documented range "
        "[1e4, 1e6] N/m, paper 003's 1e6 N/m its stiff end",
        _WALL_PARAMS["K_e"],
    ),
    Condition(
        "B_e",
        NOMINAL["B_e"],
        NOMINAL["B_e"],
        RANDOM_RANGES["B_e"],
        "paper 003's simulations (Figs. 5-8)",
        _WALL_PARAMS["B_e"],
    ),
    Condition(
        "v0",
        NOMINAL["v0"],
        NOMINAL["v0"],
        RANDOM_RANGES["v0"],
        "assumption (docs/papers.md A23: not given; the phase-plane start of Fig. 3)",
        _WALL_PARAMS["v0"],
    ),
    Condition(
        "x_e",
        NOMINAL["x_e"],
        NOMINAL["x_e"],
        RANDOM_RANGES["x_e"],
        "paper 003's simulations (Figs. 5-8)",
        _WALL_PARAMS["x_e"],
    ),
    Condition(
        "velocity_noise",
        0.0,
        0.01,
        None,
        "paper 003 §8: 10 % of the noise-free maximum (docs/papers.md A22: printed 0.1)",
    ),
    Condition("acceleration_noise", 0.0, 10.0, None, "paper 003 §8"),
    Condition(
        "force_noise",
        0.0,
        0.5,
        None,
        "assumption: a strain-gauge force sensor, 0.5 N std (0.5 % of ff) per sample",
    ),
)

#: the conditions table of the docstrings, indented as their text
_CONDITIONS_MD = textwrap.indent(condition_table_md(CONDITIONS), "    ").lstrip()

#: the task's own argument and reset option: the force reference
_FF = Param(
    "ff", NOMINAL["ff"], low=0.0, high=1000.0, open_low=True, unit="N", doc="force reference"
)


def _impact_physics(dt: float, K_e: float, B_e: float, base: PhysicsSettings) -> PhysicsSettings:
    """Global compliant contact (docs/papers.md PB2): CFM = 1/B_e, ERP = K_e dt / B_e."""
    return base.with_(contact_erp=K_e * dt / B_e, global_cfm=1.0 / B_e)


@dataclass(frozen=True)
class TaskImpedance:
    """The impedance (8) of every task axis a baseline starts from, one float per axis: the
    normal axis holds paper 003's nominal values (the baseline's gains replace them), the others
    (ArmImpact-v0's x and phi) the stiff hold that keeps them at ``x_ref``."""

    #: impedance mass M_d (kg; kg m^2 for phi)
    M_d: tuple
    #: impedance damping B_d (N s/m)
    B_d: tuple
    #: impedance stiffness K_d (N/m)
    K_d: tuple
    #: feed-forward force FF of (8) (N): ff into the wall along the normal axis
    ff: tuple
    #: the known start pose the stiffness pulls to (m, rad)
    x_ref: tuple


@dataclass(frozen=True)
class ImpactContext(ControllerContext):
    """What the impact baselines know: the robot, its plant model (the decoupling (7)), the task
    impedance, the commanded force and (``conditions``, the env's nominal conditions) the rated
    noise of the measurements; never the episode's K_e, B_e or the wall position beyond the
    known start pose (``conditions`` holds only their nominal values)."""

    #: "slider" (Impact-v0) or "a465_planar" (ArmImpact-v0)
    robot: str
    #: the robot's model (kinematics, dynamics)
    model: SliderModel | PlanarA465Model
    #: the task state of an observation and the decoupling (7), :mod:`contactgym.models.plants`
    plant: SliderPlant | PlanarArmPlant
    #: index of the wall's normal in the task vector (0: slider x, 1: arm y)
    normal_axis: int
    #: the impedance (8) of the task axes
    impedance: TaskImpedance
    #: force reference ff (N)
    ff: float
    #: write-only channel the policy reports its impedance in ("M_d", "B_d", "switches",
    #: "stopped"); the env logs it, nothing flows back
    telemetry: dict


class _ImpactEnv(ContactEnv):
    """Shared task logic of the two impact envs (subclasses set the robot and the geometry)."""

    max_penetration = 0.05
    playback_speed = 0.02  # slow motion x50: 0.3 s of impact in a 15 s clip
    action_floats = True  # the laws run on floats: _apply_action takes the action's floats
    baselines = {
        "fixed": _IMPEDANCE + "make_fixed",
        "fixed_light": _IMPEDANCE + "make_fixed_light",
        "mass_switching": _IMPEDANCE + "make_mass_switching",
        "mass_switching_no_stop": _IMPEDANCE + "make_mass_switching_no_stop",
        "mass_switching_hold_max": _IMPEDANCE + "make_mass_switching_hold_max",
        "mass_switching_readjust": _IMPEDANCE + "make_mass_switching_readjust",
        "mass_switching_readjust_literal": _IMPEDANCE + "make_mass_switching_readjust_literal",
        "switching_Mmin_10p0": _IMPEDANCE + "make_switching_Mmin_10p0",
        "switching_Mmin_5p0": _IMPEDANCE + "make_switching_Mmin_5p0",
        "switching_Mmin_0p1": _IMPEDANCE + "make_switching_Mmin_0p1",
        "switching_Mmin_0p01": _IMPEDANCE + "make_switching_Mmin_0p01",
        "switching_Mmin10_Mmax_20": _IMPEDANCE + "make_switching_Mmin10_Mmax_20",
        "switching_Mmin10_Mmax_50": _IMPEDANCE + "make_switching_Mmin10_Mmax_50",
        "switching_Mmin10_Mmax_100": _IMPEDANCE + "make_switching_Mmin10_Mmax_100",
        "switching_Mmin10_Mmax_1000": _IMPEDANCE + "make_switching_Mmin10_Mmax_1000",
    }
    band_pct = 5.0
    n_task = 1  # task-space dimensions (the slider's x; the arm's x, y, phi)
    params = (
        Param("duration", 0.3, low=0.0, open_low=True, unit="s", doc="episode length"),
        _FF,
        Param(
            "force_weight",
            1.0,
            low=0.0,
            doc="weight of the reward's force term (the relative force error times the period "
            "in ms)",
        ),
    )
    reset_options = (_FF,)
    condition_table = CONDITIONS
    log_columns = (
        Column("t", (), "s", "time"),
        Column("position", (), "m", "tip position along the wall normal"),
        Column("velocity", (), "m/s", "true normal velocity"),
        Column("acceleration", (), "m/s^2", "true mean normal acceleration of the last period"),
        Column("velocity_measured", (), "m/s", "observed normal velocity (with noise)"),
        Column("acceleration_measured", (), "m/s^2", "observed normal acceleration (with noise)"),
        Column("force", (), "N", "normal contact force F_c >= 0"),
        Column("in_contact", (), "", "the tip touches the wall", dtype=bool),
        Column("M_d", (), "kg", "the policy's normal impedance mass (NaN: not reported)"),
        Column("B_d", (), "N s/m", "the policy's normal impedance damping (NaN: not reported)"),
    )

    # -------------------------------------------------------------- arguments
    def _setup(self) -> None:
        p = self.params
        self.duration = p.duration
        c = self.nominal_conditions
        # the current episode's K_e, B_e, v0, x_e (its conditions) and ff
        self.episode_params = {k: c[k] for k in _WALL_PARAMS} | {"ff": p.ff}
        self._T = self.settings.control_dt
        self._force_weight = p.force_weight
        self._band = self.band_pct / 100.0
        self._build_robot_model()  # model, plant, torque_limit, action_space
        self._zero_task = [0.0] * self.n_task
        self._nv = self._na = self._zero_task  # no noise: none drawn

    def _episode_params(self, options: dict) -> dict:
        """K_e, B_e, v0, x_e (this episode's conditions) and ff (the reset option, else the
        argument)."""
        c = self.conditions
        return {k: c[k] for k in _WALL_PARAMS} | {"ff": options.get("ff", self.params.ff)}

    def _sensing(self) -> None:
        """This episode's measurement noise (paper 003 §8, docs/papers.md AN11): uniform on
        [-b, b] for velocity and acceleration, drawn as low + (high - low) u, u ~ U[0, 1)
        (Generator.uniform's formula), and the force sensor's Gaussian noise."""
        c = self.conditions
        self.noise = {"velocity": c.velocity_noise, "acceleration": c.acceleration_noise}
        self._noise_lo = {k: -b for k, b in self.noise.items()}
        self._noise_range = {k: b - (-b) for k, b in self.noise.items()}
        self._noisy = self.noise["velocity"] > 0 or self.noise["acceleration"] > 0
        self.force_noise = ForceNoise(sigma=c.force_noise)
        self._force_noisy = c.force_noise > 0

    # ------------------------------------------------------------------ hooks
    def _build(self, options: dict) -> None:
        self.episode_params = p = self._episode_params(options)
        self._sensing()
        self._ff = p["ff"]
        world = self.world
        world.settings = _impact_physics(world.dt, p["K_e"], p["B_e"], self.settings)
        world.configure()  # per-episode K_e, B_e
        self.wall = Wall(p["K_e"], p["B_e"], p["x_e"])
        self._build_scene(p)
        # plausibility bound: twice what the actuators can hold plus the largest force the wall
        # can return to the normal mass m arriving at v0, v0 (sqrt(K_e m) + B_e)
        m, actuators = self._normal_mass_and_force()
        wall_peak = p["v0"] * (math.sqrt(p["K_e"] * m) + p["B_e"])
        self.max_contact_force = self.FORCE_BOUND_FACTOR * (actuators + wall_peak)
        self._limit = self.torque_limit.tolist()
        self.sensor = ContactSensor(world, self.robot.body, self.contact_link, self.surface)
        self._v = None  # no earlier velocity: the first measured acceleration is 0
        self.telemetry = {}

    def reset(self, *, seed=None, options=None):
        obs, info = super().reset(seed=seed, options=options)
        self._after_step(obs)  # the log's first row: the state at impact, t = 0
        return obs, info

    def _noise_draw(self):
        """Bounded uniform noise on velocity, acceleration (docs/papers.md A22), one draw a period:
        the same stream and values as ``rng.uniform(-b, b, n)`` for velocity then acceleration.
        ``_nv``, ``_na``: lists of n floats (zeros for a bound of 0: no draw)."""
        n = self.n_task
        draw_v, draw_a = self.noise["velocity"] > 0, self.noise["acceleration"] > 0
        u = self.np_random.random(n * (draw_v + draw_a))
        lo, rg = self._noise_lo, self._noise_range
        self._nv = (lo["velocity"] + rg["velocity"] * u[:n]).tolist() if draw_v else self._zero_task
        self._na = (
            (lo["acceleration"] + rg["acceleration"] * u[-n:]).tolist()
            if draw_a
            else self._zero_task
        )

    def _apply_action(self, action: list) -> None:
        self.robot.set_torques([a * t for a, t in zip(action, self._limit, strict=True)])

    def _observe(self) -> dict:
        """Sense (contact, the true task state ``_x``, ``_v``, ``_acc`` = x''_{k-1}, the mean
        over the last period (docs/papers.md AN11), their measurements ``_v_meas``, ``_a_meas``
        with bounded noise where set, and the force sensor's ``_f_meas`` (the contact force
        on the robot, Gaussian noise where ``force_noise`` is set) and its normal component
        ``_fn_meas``), then the robot's observation of them."""
        self.contact_reading = r = self.sensor.read()  # the base reads contact and penetration
        v_prev = self._v
        self._read_state()
        self._acc = self._zero_task if v_prev is None else self._finite_difference(self._v, v_prev)
        if self._noisy:
            self._noise_draw()
            self._v_meas = [v + n for v, n in zip(self._v, self._nv, strict=True)]
            self._a_meas = [a + n for a, n in zip(self._acc, self._na, strict=True)]
        else:
            self._v_meas, self._a_meas = self._v, self._acc
        force = r.force_xyz[: self.n_force]
        if self._force_noisy:
            force = self.force_noise.apply(force, 0.0, self.np_random)
            self._f_meas, self._fn_meas = force, self.normal_sign * float(force[self.normal_axis])
        else:
            self._f_meas, self._fn_meas = force, r.normal_force
        return self._observation()

    def _reward_terms(self, obs: dict) -> dict:
        """``force``: -|F_c - ff|/ff integrated over the control period, in ms, times
        ``force_weight``."""
        ff = self._ff
        error = abs(self.contact_reading.normal_force - ff) / ff * self._T * 1e3
        return {"force": -self._force_weight * error}

    def _is_success(self) -> bool:
        ff = self._ff
        return abs(self.contact_reading.normal_force - ff) <= self._band * ff

    def _after_step(self, obs: dict) -> None:
        n, tel, r = self.normal_axis, self.telemetry, self.contact_reading
        self.log.append(
            t=self.world.time,
            position=self._x[n],
            velocity=self._v[n],
            acceleration=self._acc[n],
            velocity_measured=self._v_meas[n],
            acceleration_measured=self._a_meas[n],
            force=r.normal_force,
            in_contact=r.in_contact,
            M_d=tel.get("M_d", math.nan),
            B_d=tel.get("B_d", math.nan),
        )

    def _episode_metrics(self, unstable: bool) -> dict:
        log = self.episode_log
        p = self.episode_params
        m = impact_metrics(log["t"], log["force"], log["in_contact"], p["ff"], self.band_pct)
        m["switches"] = int(self.telemetry.get("switches", 0))
        m.update(self._exact_check(log, m))
        m["unstable"] = bool(unstable)
        m["success"] = bool(not unstable and np.isfinite(m["settling_time_ms"]))
        for k in ("K_e", "B_e", "v0"):  # copies of episode_params kept in the evaluation's records
            m[k] = p[k]
        return m

    def _environment_params(self) -> dict:
        return dict(self.episode_params)

    def _exact_check(self, log, m) -> dict:
        """Errors against the exact linear model [10] when the impedance was constant."""
        nan = {"peak_err_vs_exact_pct": float("nan"), "duration_err_vs_exact_pct": float("nan")}
        Md, Bd = log["M_d"][1:], log["B_d"][1:]
        if Md.size == 0 or not np.all(np.isfinite(Md)) or np.ptp(Md) > 0 or np.ptp(Bd) > 0:
            return nan
        p = self.episode_params
        half_period = np.pi * np.sqrt(Md[0] / p["K_e"])
        horizon = min(self.duration, 1.5 * half_period)
        ref = impedance_response(
            Md[0], Bd[0], 0.0, p["ff"], self.wall, p["v0"], horizon, half_period / 5000
        )
        ex = impact_metrics(ref["t"], ref["force"], ref["in_contact"], p["ff"], self.band_pct)
        if not ex["contact_losses"]:
            return nan
        return {
            "peak_err_vs_exact_pct": 100 * (m["peak_force_N"] / ex["peak_force_N"] - 1),
            "duration_err_vs_exact_pct": 100
            * (m["contact_duration_ms"] / ex["contact_duration_ms"] - 1),
        }

    def _context(self, robot: str, impedance: TaskImpedance) -> ImpactContext:
        return ImpactContext(
            dt=self.settings.control_dt,
            torque_limit=self.torque_limit,
            robot=robot,
            model=self.model,
            plant=self.plant,
            normal_axis=self.normal_axis,
            impedance=impedance,
            ff=self.episode_params["ff"],
            telemetry=self.telemetry,
            conditions=self.nominal_conditions,
        )


class ImpactEnv(_ImpactEnv):
    """Paper 003's 1-DOF impact: a 10 kg prismatic slider hits a compliant wall.

    ## Description
    A slider of mass m = 10 kg moves along +x and touches a wall at x_e at t = 0 with velocity
    v0. The wall is a unilateral spring-damper F_c = K_e (x - x_e) + B_e x' >= 0 [9] (K_e, B_e
    unknown to the controller). The actuator force should bring F_c to ff without a large peak
    and without bouncing. The exact solution of this linear model (``models.impact``) is the
    reference the simulation is checked against.

    ## Action Space
    ``Box(-1, 1, (1,), float32)``: the actuator force u = a * 1e6 N (an ideal force source; the
    baselines' impedance masses down to 0.01 kg command ~1e5 N at impact).

    ## Observation Space
    ``Dict`` of float64 boxes (``observation_fields``):

    | key | shape | meaning |
    |---|---|---|
    | ``position`` | (1,) | tip centre x (m, world; the wall position is unknown) |
    | ``velocity`` | (1,) | x' (m/s) + uniform noise n_v |
    | ``acceleration`` | (1,) | measured x'' of the last period, (v_k - v_{k-1})/T + noise n_a |
    | ``force`` | (1,) | contact force on the robot along +x (N), = -F_c (+ sensor noise) |
    | ``normal_force`` | (1,) | F_c >= 0 (N; with sensor noise: -``force``) |
    | ``force_ref`` | (1,) | ff (N) |
    | ``time`` | (1,) | t (s) |

    ## Rewards
    One term, ``force``: -``force_weight`` |F_c - ff|/ff per control period, times the period
    in ms (with the default weight 1, the negative time integral of the relative force error, in
    ms). ``info["reward_terms"]`` holds it.

    ## Starting State
    Tip touching the wall (x = x_e) at velocity v0 (default 0.1 m/s), t = 0.

    ## Episode End
    Truncated after ``duration`` (default 0.3 s); terminated with ``info["unstable"]`` if the
    state is not finite, the penetration exceeds 5 cm or the contact force passes
    ``max_contact_force`` = 2 (F_act + v0 (sqrt(K_e m) + B_e)): twice the actuator's force limit
    plus the largest force the wall returns to the mass m arriving at v0 (2 MN with the slider's
    ideal 1 MN actuator; ArmImpact-v0: m the arm's normal effective mass, F_act the largest tip
    force its torque limits hold, about 28 kN; ``episode_metrics["implausible_force"]``).
    Registered with
    ``max_episode_steps=30000`` (0.3 s at 10 us; ArmImpact-v0 the same); a longer ``duration``
    or a shorter control period needs ``gymnasium.make(..., max_episode_steps=N)`` with N the
    episode's length (or -1: no TimeLimit), else ``reset`` raises ``ValueError``; a
    ``TimeLimit`` cut (``gymnasium.make(..., max_episode_steps=n)``) gets
    ``info["episode_metrics"]`` of the episode so far. The last step's ``info`` also carries
    ``episode_params``: the episode's ``K_e``, ``B_e``, ``v0``, ``x_e``, ``ff`` (drawn or set at
    reset) and ``conditions`` (all of the episode's conditions; ``episode_metrics`` repeats
    ``K_e``, ``B_e``, ``v0`` for the evaluation's records);
    ``env.unwrapped.episode_params`` holds them during the episode, ``episode_log`` one row per
    control step from t = 0 (``log_columns``). The baselines read ``controller_context()``, an
    :class:`ImpactContext`.

    ## Arguments
    ``physics`` (dict of PhysicsSettings fields; default dt = 2e-6 s, 5 physics steps per
    control period of 10 us; the control period is ``dt * steps_per_control``, so give both to
    change it), ``duration``, ``ff`` (force reference, (0, 1000] N), ``force_weight``, and the
    conditions (``contactgym.envs.conditions``): ``conditions="ideal" | "hardware"`` (the
    profile; ``contactgym/ImpactHardware-v0`` is the hardware one), ``randomize`` and one
    argument per condition, None meaning the profile's value: the wall ``K_e`` ([1e3, 1e8]
    N/m), ``B_e`` ([0.1, 1e4] N s/m), ``v0`` ((0, 2] m/s), ``x_e`` ([-0.1, 0.1] m) and the
    measurement noise ``velocity_noise`` (bound of the uniform n_v, m/s), ``acceleration_noise``
    (bound of n_a, m/s^2), ``force_noise`` (std of the force sensor's Gaussian noise, N).
    ``reset(options=...)`` accepts ``ff``, ``randomize`` and every condition (that episode's
    value). Resolution of a condition at reset: the reset option, the argument, with
    ``randomize`` a draw from its range (K_e log-uniform in [1e4, 1e6] N/m, B_e log-uniform in
    [1, 100] N s/m, v0 uniform in [0.05, 0.2] m/s, x_e uniform in [-0.01, 0.01] m, drawn in that
    order), the profile's value (the hardware K_e: drawn log-uniform in [1e4, 1e6] N/m).

    ## Conditions
    The ideal profile is the paper's simulations (the defaults of the env before conditions);
    the hardware profile adds the paper's measurement noise (§8), a force sensor and a wall
    whose stiffness is known only as a range (docs/conditions/impact.md: the baselines' hardware
    additions, published gains and results):

    {conditions}

    ## Physics
    | setting | value |
    |---|---|
    | physics step / control period | 2e-6 s / 1e-5 s (5 steps, the force held over them) |
    | contact | global CFM = 1/B_e, ERP = K_e dt/B_e (re-applied each reset), slop 0 |
    | solver iterations | 10; gravity along -z (normal to the motion) |
    | restitution, friction | 0 |
    | contact sensor | sum of getContactPoints normal forces on the sphere face, sampled |
    |  | at the end of each control period (that instant's force, not the period's mean) |

    Why 5 physics steps: the controller's period stays the paper's 10 us; the plant is
    integrated on a finer grid (docs/papers.md C5) so that
    the Python cost of an env step stays small next to the physics (the README's throughput target),
    at about the old cost per control step; ``physics={"dt": 1e-6, "steps_per_control": 10}``
    is the finer choice (about 1.7x the cost). Measured against the exact model (the same
    controller on the exact linear plant, ``models.impact``):

    | check (physics step x steps per period) | 1 us x 10 | 2 us x 5 | 10 us x 1 | 50 us x 1 |
    |---|---|---|---|---|
    | ``fixed`` first-impact peak | +0.003 % | +0.007 % | +0.035 % | +0.18 % |
    | ``fixed`` first-contact duration | +0.001 % | +0.001 % | -0.08 % | -0.17 % |
    | ``fixed`` ring-down damping ratio | 0.00263 | 0.00261 | 0.00269 | 0.0050 |
    | ``mass_switching`` peak, settling | 204.3, 18.8 | 204.3, 18.8 | 204.7, 18.9 | 207.9, 18.4 |
    | ``switching_Mmin_0p1`` peak | 132.7 N | 132.7 N | 133.1 N | 136.5 N |
    | ``fixed_light`` peak over 0.3 s | 240.2 N | 240.4 N | 241.4 N | 918 N (a) |

    The control period is 10 us in the first three columns (2 us x 5 is the default) and 50 us
    in the last (the quick evaluation set's). At 100 us x 1: +0.36 %, -0.59 %, 0.0067.
    Peaks in N, settling times in ms. (a) sampled-loop pumping (352 N within the quick set's
    50 ms).

    (Exact continuous loop: 430.4 N, 11.87 ms, damping ratio 0.00232 (0.00234 sampled at
    10 us); 204 N / 19 ms; 132 N; 239 N.) The ring-down is over-damped by 13-16 % (coefficient
    of restitution 0.9918 vs 0.9927 exact) at every step from 1e-5 down to 1e-6 s: Bullet's
    compliant contact adds damping that a finer step does not remove (the "dt <= 1e-6" of
    docs/papers.md PB2 does not hold for this route); the peak and the contact duration
    converge. The sampled impedance loop needs a period well below sqrt(M_min/K_e) (32 us at
    1 kg, 3 us at 0.01 kg):
    the M_min = 0.01 kg case of Fig. 5 runs at a 2 us period in ``evaluation_cases``.

    ## Rendering
    The slider, its tip and the wall from the side (``camera``). ``playback_speed = 0.02``:
    slow motion x50, in the GUI and in videos (``render_mode="rgb_array_list"``, 30 fps): a frame
    every 0.67 ms of simulated time, every 67th control step (10 us); the 0.3 s episode plays in
    15 s (451 frames; rendered frame by frame it would be 30,000).

    ## Version History
    * v0: initial version (physics step 1e-5 s x 1 per period until the throughput pass
      made it 2e-6 s x 5; the control period stayed 10 us).
    * Same id, on the declarative env skeleton: every evaluation figure bitwise unchanged;
      unknown arguments raise ``ValueError`` (was ``TypeError``); reward weights are arguments
      with the old constants as defaults and ``info["reward_terms"]`` holds the terms: param
      ``force_weight``; the episode's drawn wall in ``env.episode_params`` (``env.params`` are
      the arguments).
    * Same id, with conditions (ideal profile = the former defaults, every ideal evaluation
      figure bitwise unchanged): the ``noise`` argument becomes the catalogue conditions
      ``velocity_noise`` + ``acceleration_noise`` (``noise=True`` is ``velocity_noise=0.01,
      acceleration_noise=10.0``; ``noise={"velocity": 0.1}`` is ``velocity_noise=0.1,
      acceleration_noise=10.0``); new condition ``force_noise``; ``K_e``, ``B_e``, ``v0``,
      ``x_e`` are conditions (arguments and reset options as before) and the env's own
      ``randomize`` is the base's, drawing the same ranges in the same order (the same walls,
      bitwise); an explicit argument or reset option now wins over ``randomize`` without a
      draw (the old env drew all four, then overwrote the given ones); ``ImpactContext`` drops
      ``velocity_noise`` and ``acceleration_noise`` for ``conditions`` (the nominal ones);
      ``info["episode_params"]`` adds ``conditions``; new id ``contactgym/ImpactHardware-v0``.
    """

    __doc__ = __doc__.replace("{conditions}", _CONDITIONS_MD)

    physics = PhysicsSettings(dt=2e-6, steps_per_control=5, contact_slop=0.0)
    normal_axis = 0
    n_force, normal_sign = 1, -1.0  # the sensed force: x, = -F_c
    camera = {"eye": (-0.12, -0.32, 0.1), "target": (0.0, 0.0, 0.0), "up": (0.0, 0.0, 1.0)}
    observation_fields = (
        Field("position", 1, "m", "tip centre x (world; the wall position is unknown)"),
        Field("velocity", 1, "m/s", "x' + uniform noise n_v"),
        Field("acceleration", 1, "m/s^2", "(v_k - v_{k-1})/T of the last period + noise n_a"),
        Field("force", 1, "N", "contact force on the robot along +x, = -F_c"),
        Field("normal_force", 1, "N", "F_c >= 0"),
        Field("force_ref", 1, "N", "ff"),
        Field("time", 1, "s", "t"),
    )

    def _build_robot_model(self):
        self.model = SliderModel()
        self.plant = SliderPlant(self.model.mass)
        self.torque_limit = self.model.torque_limit
        self.action_space = torque_action_space(1)

    def _normal_mass_and_force(self) -> tuple[float, float]:
        """The slider's mass (kg) and its actuator's force limit (N)."""
        return self.model.mass, float(self.torque_limit[0])

    def _build_scene(self, p):
        q0 = p["x_e"] - self.model.tip_offset
        self.robot = Robot(self.world, "slider", q0=[q0])
        self.robot.reset_state([q0], [p["v0"]])
        self.contact_link = 0  # the sphere face sits on the slider link (see slider_spec)
        wall = Plane(np.array([p["x_e"], 0.0, 0.0]), np.array([-1.0, 0.0, 0.0]))
        self.surface = build_surface(
            self.world, wall, self.model.spec.extra["tip_radius"], ContactParameters(), size=0.2
        )
        self.robot.set_dynamics(0, lateralFriction=0.0, restitution=0.0)
        self._x_base = float(self.model.base_xyz[0])

    def _read_state(self) -> None:
        """Slider position (the model's fk on floats) and velocity, as 1-element lists."""
        q, dq = self.robot.state_lists()
        self._x = [self._x_base + q[0] + self.model.tip_offset]  # model.fk
        self._v = dq

    def _finite_difference(self, v, v_prev):
        return [(v[0] - v_prev[0]) / self._T]

    def _observation(self) -> dict:
        return {
            "position": self._x,
            "velocity": self._v_meas,
            "acceleration": self._a_meas,
            "force": self._f_meas,
            "normal_force": self._fn_meas,
            "force_ref": self._ff,
            "time": self.world.time,
        }

    def controller_context(self) -> ImpactContext:
        x_start = self.episode_params["x_e"]  # the known start point (the tip starts at the wall)
        target = TaskImpedance(
            M_d=(10.0,), B_d=(1.0,), K_d=(0.0,), ff=(self.episode_params["ff"],), x_ref=(x_start,)
        )
        return self._context("slider", target)


class ArmImpactEnv(_ImpactEnv):
    """Paper 003's realistic case: the planar CRS A465 tip hits a horizontal compliant surface.

    ## Description
    The thesis's planar A465 (joints 2, 3, 5; gravity along -y) holds its tool vertical
    (phi = -pi/2) with the tip centre at (0.45, 0.15 + x_e) m, touching a horizontal surface
    below it, and moves down at v0 at t = 0. The surface is the same unilateral spring-damper
    as in ``Impact-v0`` along its normal +y. The arm's normal effective mass at the start pose is
    (J H^-1 J^T)^-1_yy = 10.7 kg. The baselines decouple the task space [5]-[7] with the arm
    model and impose the impedance (8) on (x, y, phi): the normal axis y follows the paper's
    schedule, x and phi are held by a stiff impedance (M 1, B 100, K 2500).

    ## Action Space
    ``Box(-1, 1, (3,), float32)``: joint torques, times ``torque_scale`` x (250, 150, 40) N m
    (default torque_scale 10: the impact study assumes the paper's ideal actuators; with 1 the
    switching baselines saturate at impact).

    ## Observation Space
    ``Dict`` of float64 boxes: ``q`` (3,), ``dq`` (3,) joint state; ``position`` (3,) task pose
    (x, y, phi); ``velocity`` (3,) task velocity J q' + noise; ``acceleration`` (3,) measured
    task acceleration of the last period + noise; ``force`` (2,) contact force on the tip (world
    x, y; F_y = +F_c when pressing; + sensor noise); ``normal_force`` (1,) F_c >= 0 (with sensor
    noise: the measured F_y); ``force_ref`` (1,) ff;
    ``time`` (1,).

    ## Rewards
    As ``Impact-v0``.

    ## Starting State
    As ``Impact-v0`` (the wall position x_e shifts the surface height).

    ## Episode End
    As ``Impact-v0``.

    ## Arguments
    The profile ``conditions`` ("ideal" or "hardware", ``randomize``: see Conditions) as for
    Impact-v0.
    Those of ``Impact-v0`` (``duration``, ``ff``, ``force_weight``, the conditions: the same
    table; the same reset options) and ``torque_scale`` (positive, default 10; see Action
    Space). ``contactgym/ArmImpactHardware-v0`` is the hardware profile.

    ## Conditions
    As ``Impact-v0`` (the force sensor's noise on both measured components, F_x and F_y):

    {conditions}

    ## Physics
    | setting | value |
    |---|---|
    | physics step / control period | 2e-6 s / 1e-5 s (5 steps, the torques held over them) |
    | contact | global CFM = 1/B_e, ERP = K_e dt/B_e, slop 0, frictionless, 1 cm ball tip |
    | gravity | -9.81 m/s^2 along y (compensated by the baselines' model) |
    | joint damping | thesis values, applied by PyBullet and in the model |

    Five physics steps per period are the fewest that keep the Python cost of an env step (and
    of the decoupling baselines) within the README's overhead targets. Against the exact 1-DOF
    model, the ``fixed`` first impact: peak +0.004 %, contact duration +0.001 %, ring-down
    damping ratio 0.00263 (exact 0.00232); at 1e-5 s x 1 (v0 before the finer grid): +0.029 %,
    +0.001 %, 0.00242; at 5e-5 s x 1: +0.15 %, +0.25 %, 0.0037.

    ## Rendering
    The planar arm and the surface from above (``camera``). ``playback_speed = 0.02``: slow
    motion x50, in the GUI and in videos (``render_mode="rgb_array_list"``, 30 fps): a frame
    every 0.67 ms of simulated time, every 67th control step (10 us); the 0.3 s episode plays in
    15 s.

    ## Version History
    * v0: initial version (physics step 1e-5 s x 1 per period until the throughput pass
      made it 2e-6 s x 5; the control period stayed 10 us).
    * Same id, with conditions: the renames of ``Impact-v0`` (``noise`` becomes
      ``velocity_noise`` + ``acceleration_noise``, new ``force_noise``, the wall and
      ``randomize`` through the base, explicit values win without a draw; ideal figures
      bitwise unchanged); new id ``contactgym/ArmImpactHardware-v0``.
    """

    __doc__ = __doc__.replace("{conditions}", _CONDITIONS_MD)

    physics = PhysicsSettings(
        dt=2e-6, steps_per_control=5, contact_slop=0.0, gravity=(0.0, -9.81, 0.0)
    )
    normal_axis = 1
    n_force, normal_sign = 2, 1.0  # the sensed force: world x, y; F_y = +F_c
    n_task = 3
    start_xy = (0.45, 0.15)
    hold = {"M_d": 1.0, "B_d": 100.0, "K_d": 2500.0}
    camera = {"eye": (0.3, 0.12, 0.85), "target": (0.3, 0.2, 0.0), "up": (0.0, 1.0, 0.0)}
    params = _ImpactEnv.params + (
        Param(
            "torque_scale",
            10.0,
            low=0.0,
            open_low=True,
            doc="multiplies the A465's torque limits (10: the paper's ideal actuators)",
        ),
    )
    observation_fields = (
        Field("q", 3, "rad", "joint angles"),
        Field("dq", 3, "rad/s", "joint velocities"),
        Field("position", 3, "m, rad", "task pose (x, y, phi)"),
        Field("velocity", 3, "m/s, rad/s", "task velocity J q' + noise"),
        Field("acceleration", 3, "m/s^2, rad/s^2", "task acceleration of the last period + noise"),
        Field("force", 2, "N", "contact force on the tip (world x, y; F_y = +F_c when pressing)"),
        Field("normal_force", 1, "N", "F_c >= 0"),
        Field("force_ref", 1, "N", "ff"),
        Field("time", 1, "s", "t"),
    )

    def _build_robot_model(self):
        self.torque_scale = self.params.torque_scale
        self.model = PlanarA465Model()
        self.plant = PlanarArmPlant(self.model)
        self.torque_limit = self.model.torque_limit * self.torque_scale
        self.action_space = torque_action_space(3)

    def _start_pose(self, p):
        return np.array([self.start_xy[0], self.start_xy[1] + p["x_e"], -np.pi / 2])

    def _normal_mass_and_force(self) -> tuple[float, float]:
        """The arm's effective mass along the surface normal y at the start pose,
        1 / (J H^-1 J^T)_yy (kg), and the largest tip force its torque limits hold there (N)."""
        q0 = self.robot.state()[0]
        J, H = self.model.jacobian(q0), self.model.mass_matrix(q0)
        m = 1.0 / (J @ np.linalg.solve(H, J.T))[1, 1]
        return float(m), self.model.max_tip_force(q0, self.torque_limit)

    def _build_scene(self, p):
        x0 = self._start_pose(p)
        q0 = self.model.ik(x0)
        dq0 = np.linalg.solve(self.model.jacobian(q0), [0.0, -p["v0"], 0.0])
        self.robot = Robot(self.world, "a465_planar", q0=q0)
        self.robot.reset_state(q0, dq0)
        self.contact_link = self.robot.tip_link
        surface = Plane(x0[:2].copy(), np.array([0.0, 1.0]))
        self.surface = build_surface(
            self.world, surface, self.model.spec.extra["tip_radius"], ContactParameters(), size=0.1
        )

    def _read_state(self) -> None:
        """Joint state and the task pose and velocity J q' (closed forms on floats)."""
        self._q, self._dq = self.robot.state_lists()
        self._x, self._v = self.plant.pose_velocity(self._q, self._dq)

    def _finite_difference(self, v, v_prev):
        T = self._T
        return [(v[0] - v_prev[0]) / T, (v[1] - v_prev[1]) / T, (v[2] - v_prev[2]) / T]

    def _observation(self) -> dict:
        return {
            "q": self._q,
            "dq": self._dq,
            "position": self._x,
            "velocity": self._v_meas,
            "acceleration": self._a_meas,
            "force": self._f_meas,
            "normal_force": self._fn_meas,
            "force_ref": self._ff,
            "time": self.world.time,
        }

    def controller_context(self) -> ImpactContext:
        x0 = self._start_pose(self.episode_params)  # the known start pose
        h, ff = self.hold, self.episode_params["ff"]
        target = TaskImpedance(
            M_d=(h["M_d"], 10.0, h["M_d"]),
            B_d=(h["B_d"], 1.0, h["B_d"]),
            K_d=(h["K_d"], 0.0, h["K_d"]),
            ff=(0.0, -ff, 0.0),
            x_ref=tuple(x0.tolist()),
        )
        return self._context("a465_planar", target)


# ------------------------------------------------------------------------ evaluation cases
#: docs/papers.md AN12: "indicative values from our reconstruction" (exact model at 1 us;
#: NOT the paper's)
_RECON = {
    "fig5: M_min=10": (430.0, float("inf")),
    "fig5: M_min=5": (333.0, 94.0),
    "fig5: M_min=1": (204.0, 19.0),
    "fig5: M_min=0.1": (132.0, 5.9),
    "fig5: M_min=0.01": (110.0, 4.2),
    "fig6: M_max=10": (430.0, float("inf")),
    "fig6: M_max=20": (423.0, 149.0),
    "fig6: M_max=50": (418.0, 92.0),
    "fig6: M_max=100": (417.0, 78.0),
    "fig6: M_max=1000": (416.0, 105.0),
    "fig7a: M_d=10": (430.0, float("inf")),
    "fig7b: M_d=1": (239.0, float("inf")),
    "fig7c: switching": (204.0, 19.0),
    "fig7d: readjust literal": (204.0, 7.3),
    "fig8: noise 0.01 m/s": (209.0, 70.0),
    "fig8: noise 0.1 m/s": (219.0, 280.0),
}


def _case(
    scenario, baseline, env_id, env_kwargs, seeds, paper, options=None, gains=None, conditions=None
):
    recon = _RECON.get(scenario)
    case = {
        "scenario": scenario,
        "env_id": env_id,
        "baseline": baseline,
        "env_kwargs": env_kwargs,
        "reset_options": options or {},
        "seeds": seeds,
        "paper": paper,
    }
    if gains:
        case["gains"] = gains
    if conditions is not None:
        case["conditions"] = conditions
    if recon is not None:
        case["reconstruction"] = {"peak_force_N": recon[0], "settling_time_ms": recon[1]}
    return case


def evaluation_cases(quick: bool = False) -> list[dict]:
    """Paper 003's Figs. 5-8 on Impact-v0, the 50 randomised walls, and ArmImpact-v0.

    Full mode runs at the env defaults (10 us control period, 2 us physics step) except where
    stated: the M_min = 0.01 kg (Fig. 5) and M_max = 1000 kg
    (Fig. 6) cases at a 2 us control period on the 1 us physics grid (their sampled loops need
    it: at 10 us the M_max = 1000 peak is 417.3 N instead of the exact 415.6 N), the randomised
    comparison at 50 us x 1. Fig. 6 runs 0.3 s (0.2 s at M_max = 1000), not the longer 1.5 s:
    every case that settles does so within 0.15 s. ``quick`` runs everything at 50 us x 1
    (M_min = 0.01 at 5 us x 1) with short horizons and few seeds. Every case that sets the
    physics gives both ``dt`` and ``steps_per_control`` (the control period is their product).
    ``paper`` holds the paper's qualitative claims; ``reconstruction`` our exact-model
    values (docs/papers.md AN12, not from the paper). ``env_kwargs`` go to ``gymnasium.make``:
    the full M_max = 1000 case (100,000 steps) sets its ``max_episode_steps`` there.
    """
    imp, arm = "contactgym/Impact-v0", "contactgym/ArmImpact-v0"
    # the control period is dt * steps_per_control: every case that sets the physics states both
    fast = {"dt": 5e-5, "steps_per_control": 1}  # 50 us control period, 50 us physics step
    short = {"dt": 1e-6, "steps_per_control": 2}  # 2 us control period on a 1 us grid

    def kw(duration, physics=None, **extra):
        d = {"duration": duration, **extra}
        if quick:  # everything at 50 us (5 us where the full run needs 2 us), short horizons
            d["physics"] = {"dt": 5e-6, "steps_per_control": 1} if physics == short else dict(fast)
            d["duration"] = min(duration, 0.3 if extra.pop("long", False) else 0.05)
            d.pop("long", None)
        elif physics is not None:
            d["physics"] = dict(physics)
        d.pop("long", None)
        return d

    s1 = [0]
    cases = []
    fig5 = [
        ("10", "switching_Mmin_10p0"),
        ("5", "switching_Mmin_5p0"),
        ("1", "mass_switching"),
        ("0.1", "switching_Mmin_0p1"),
        ("0.01", "switching_Mmin_0p01"),
    ]
    for m, bl in fig5:
        phys = short if m == "0.01" else None
        dur = 0.02 if m == "0.01" else 0.3
        cases.append(
            _case(
                f"fig5: M_min={m}",
                bl,
                imp,
                kw(dur, phys),
                s1,
                {
                    "peak_force_N": "falls strictly as M_min goes 10 -> 5 -> 1 -> 0.1 -> 0.01",
                    "settling_time_ms": "faster convergence with smaller M_min",
                },
            )
        )
    for m in ("10", "20", "50", "100", "1000"):
        bl = "switching_Mmin_10p0" if m == "10" else f"switching_Mmin10_Mmax_{m}"
        # u ~ -F at M_max = 1000: the sampled loop needs a short period (quick: 50 us anyway)
        phys = short if m == "1000" and not quick else None
        env_kwargs = kw(0.2 if m == "1000" else 0.3, phys, long=True)
        if phys is not None:  # 0.2 s at 2 us: longer than the registered 30,000 steps
            env_kwargs["max_episode_steps"] = 100_000  # gymnasium.make's TimeLimit
        cases.append(
            _case(
                f"fig6: M_max={m}",
                bl,
                imp,
                env_kwargs,
                s1,
                {"peak_force_N": "falls as M_max grows", "settling_time_ms": "slow at M_max=1000"},
            )
        )
    fig7 = [
        ("fig7a: M_d=10", "fixed"),
        ("fig7b: M_d=1", "fixed_light"),
        ("fig7c: switching", "mass_switching"),
        ("fig7d: readjust literal", "mass_switching_readjust_literal"),
        ("fig7d': readjust minimal (ours)", "mass_switching_readjust"),
    ]
    for sc, bl in fig7:
        cases.append(
            _case(
                sc,
                bl,
                imp,
                kw(0.3),
                s1,
                {"peak_force_N": "b < a; c drastically lower", "settling_time_ms": "d < c << a, b"},
            )
        )
    for label, b_v in (("0.01 m/s", 0.01), ("0.1 m/s", 0.1)):
        for bl, tag in (("mass_switching_no_stop", ""), ("mass_switching", " + stop rule")):
            cases.append(
                _case(
                    f"fig8: noise {label}{tag}",
                    bl,
                    imp,
                    kw(0.3, None, velocity_noise=b_v, acceleration_noise=10.0),
                    [0, 1, 2][: 1 if quick else 3],
                    {
                        "peak_force_N": "noise raises the peaks",
                        "settling_time_ms": "noise delays settling; stopping the switching helps",
                    },
                    gains={"sensing": 0.0},  # the paper's law on the raw noisy measurements
                )
            )
    seeds = list(range(3 if quick else 50))
    for bl in ("fixed", "mass_switching"):
        cases.append(
            _case(
                f"randomized: {bl}",
                bl,
                imp,
                {"duration": 0.05 if quick else 0.3, "physics": dict(fast)},
                seeds,
                {"peak_force_N": "mass_switching never peaks higher than fixed"},
                options={"randomize": True},
            )
        )
    for bl in ("fixed", "mass_switching", "mass_switching_readjust"):
        cases.append(
            _case(
                f"arm: {bl}",
                bl,
                arm,
                kw(0.1),
                s1,
                {
                    "peak_force_N": "same ordering as Impact-v0",
                    "settling_time_ms": "same ordering as Impact-v0",
                },
            )
        )
        cases.append(
            _case(
                f"arm A465 torque limits: {bl}",
                bl,
                arm,
                kw(0.1, None, torque_scale=1.0),
                s1,
                {"peak_force_N": "same ordering (actuators saturate at impact)"},
            )
        )
    cases += _hardware_cases(quick, fast)
    return cases


#: the bars of the hardware regime (docs/conditions/impact.md), per randomised wall
_HARDWARE_CLAIMS = {
    "peak_force_N": "mass_switching never peaks above fixed on the same wall",
    "settling_time_ms": "mass_switching settles on >= 90 % of the walls",
    "implausible_force": "no episode passes the plausibility bound",
}


def _hardware_cases(quick: bool, fast: dict) -> list[dict]:
    """The hardware profile (``conditions="hardware"``: the rated noise, a force sensor) on
    paper 003's scenario over randomised walls (``randomize``: K_e, B_e, v0, x_e drawn; seed s
    draws the same wall as the ideal "randomized" case's seed s): Impact-v0 over 50 walls at
    the 50 us period of the ideal comparison (3 walls, 50 ms quick), ArmImpact-v0 over 10 walls
    at its default 10 us period for 0.15 s, long enough for the softest walls to settle (1 wall,
    20 ms quick)."""
    imp, arm = "contactgym/Impact-v0", "contactgym/ArmImpact-v0"
    cases = []
    for bl in ("fixed", "mass_switching", "mass_switching_readjust"):
        cases.append(
            _case(
                f"hardware randomized: {bl}",
                bl,
                imp,
                {"duration": 0.05 if quick else 0.3, "physics": dict(fast)},
                list(range(3 if quick else 50)),
                _HARDWARE_CLAIMS,
                options={"randomize": True},
                conditions="hardware",
            )
        )
        cases.append(
            _case(
                f"arm hardware randomized: {bl}",
                bl,
                arm,
                {"duration": 0.02 if quick else 0.15},
                list(range(1 if quick else 10)),
                _HARDWARE_CLAIMS,
                options={"randomize": True},
                conditions="hardware",
            )
        )
    return cases


def robustness_cases() -> list[dict]:
    """One entry per main baseline on paper 003's wall (Fig. 7: K_e = 1e6 N/m, v0 = 0.1 m/s),
    for the evaluation's sweep of ``force_noise`` on the ideal profile (a normal impact has no
    friction axis); 20 ms at the env's default 10 us period hold the first impact and its peak,
    the main figure."""
    cases = []
    for env_id, tag in (("contactgym/Impact-v0", ""), ("contactgym/ArmImpact-v0", "arm ")):
        for bl in ("fixed", "mass_switching", "mass_switching_readjust"):
            cases.append(
                {
                    "scenario": f"{tag}fig7 wall, first 20 ms",
                    "env_id": env_id,
                    "baseline": bl,
                    "env_kwargs": {"duration": 0.02},
                    "reset_options": {},
                    "seeds": [0],
                    "metric": "peak_force_N",
                    "metric_label": "peak force (N)",
                }
            )
    return cases
