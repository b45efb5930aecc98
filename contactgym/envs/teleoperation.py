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
``Dict`` of float64 Boxes. ``"human"`` (what a slave controller may know):

| key | shape | meaning |
|---|---|---|
| q, dq | (3,) | slave joint positions (rad), velocities (rad/s) |
| force | (3,) | slave contact force sensor: force on the tip, world frame (N) |
| x_ref, dx_ref | (3,) | received reference point / velocity, slave frame (m, m/s) |
| q_ref, dq_ref | (3,) | received joint reference IK_s(x_ref) and J_s^-1 dx_ref |
| force_ref | (1,) | received force reference k lambda_ds (N) |
| time | (1,) | s |

``"agent"`` (what the operator may know): q_m, dq_m (3,), x_m (3,) master tip (world),
x_goal, dx_goal (3,) the intended master path (the human model's, z on the virtual surface),
force_feedback (3,) the received slave force, lambda_v (1,) virtual force, force_cmd (1,)
k lambda_ds, time (1,).

## Rewards
``"human"``: -e_x/5 mm - |lambda_s - force_ref|/10 N with e_x the slave's distance from the
received reference projected onto the true sphere. ``"agent"``: the same with the intended
path instead of the received reference and k lambda_ds as force target. -100 if unstable.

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
``info["unstable"]`` if the state is not finite or the tip penetrates the sphere > 1 cm. A contact
loss does not end the episode (it is counted). Registered with ``max_episode_steps=15000`` (15 s at
1 ms); a longer ``duration`` or a shorter control period needs ``gymnasium.make(...,
max_episode_steps=N)`` with N the episode's length (or -1: no TimeLimit), else ``reset`` raises
``ValueError``; a ``TimeLimit`` cut (``gymnasium.make(..., max_episode_steps=n)``) gets
``info["episode_metrics"]`` of the episode so far.

## Arguments
``operator`` ("human"|"agent"), ``delay_ms`` (>= 0, multiple of 1 ms), ``packet_loss``
([0, 1)), ``duration`` (s), ``workspace_scale`` (> 0), ``master_gains``/``slave_gains``
(overrides of ``SLAVE_GAINS`` and of ``MASTER_GAINS`` for ``"human"``, ``AGENT_MASTER_GAINS``
for ``"agent"``: w_n = 2e4, k_pv = 0.01, k_Fiv = 0.5, see their comments in
:mod:`contactgym.models.teleoperation`), ``render_mode``,
``physics``. Reset options:
``delay_ms``, ``packet_loss``, ``surface`` ({"kind": "sphere", "center", "radius"}),
``start_gap`` (m, start the slave that far above the sphere top; default 0).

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
"""

from __future__ import annotations

import math
from collections import deque

import numpy as np
from gymnasium import spaces

from ..metrics import contact_losses, tail
from ..models.arms import AnthropomorphicModel, haptic_master_spec, spatial_a465_spec
from ..models.constraints import Sphere, surface_from_dict
from ..models.small import norm3
from ..models.teleoperation import (
    AGENT_MASTER_GAINS,
    MASTER_GAINS,
    SLAVE_GAINS,
    HumanIntent,
    MasterSide,
)
from ..sim import ContactParameters, ContactSensor, PhysicsSettings, Robot, build_surface
from .base import ContactEnv, resolve_factory, torque_action_space, vector_box

SPHERE = {"kind": "sphere", "center": [0.45, 0.0, 0.1], "radius": 0.15}  # thesis 5.18
SLAVE_BASE = (0.0, 0.0, 0.0)
MASTER_BASE = (0.0, 0.6, 0.0)
MASTER_NEUTRAL_LOCAL = (0.13, 0.0, 0.12)  # master tip at the start, in its base frame
FORCE_SCALE = 10.0  # k (5.19)
TRANSIENT_S = 0.5  # length of the contact-establishment transient in the metrics (s)
PLANT_SUBSTEPS = 10  # physics steps per 1 ms control period (docs/papers.md C5)


class Channel:
    """Constant delay of ``delay_steps`` samples with i.i.d. packet loss and last-sample hold.

    ``transmit(x)`` sends x and returns what the receiver holds this sample. A dropped packet
    never arrives; the receiver then keeps the last sample it received. Before the first
    sample arrives the receiver holds ``initial``.
    """

    def __init__(self, delay_steps: int, loss: float, rng: np.random.Generator):
        self.delay_steps = int(delay_steps)
        self.loss = float(loss)
        self.rng = rng

    def reset(self, initial) -> None:
        self.held = np.array(initial, float, copy=True)
        self.queue = deque([None] * self.delay_steps)
        self.sent = self.dropped = 0

    def transmit(self, sample):
        self.sent += 1
        if self.delay_steps == 0 and self.loss == 0.0:  # an ideal channel: no queue, no draw
            self.held = np.array(sample, float)
            return self.held.copy()
        if self.loss > 0.0 and self.rng.random() < self.loss:
            self.dropped += 1
            self.queue.append(None)
        else:
            self.queue.append(np.array(sample, float))  # a copy: the sender may reuse its array
        out = self.queue.popleft()
        if out is not None:
            self.held = out
        return self.held.copy()


class WorkspaceMap:
    """x_s = c_s + scale (x_m - c_m) and its inverse (no rotation: normals are shared)."""

    def __init__(self, master_point, slave_point, scale: float = 1.0):
        self.c_m = np.asarray(master_point, float)
        self.c_s = np.asarray(slave_point, float)
        self.scale = float(scale)

    def to_slave(self, x_m):
        return self.c_s + self.scale * (np.asarray(x_m, float) - self.c_m)

    def to_master(self, x_s):
        return self.c_m + (np.asarray(x_s, float) - self.c_s) / self.scale


class EpisodeBuffer:
    """Preallocated per-sample log: ``{key: (rows, *shape)}`` float64 arrays, one row per step
    (capacity doubles if an episode is stepped past its planned length)."""

    def __init__(self, fields: dict, rows: int):
        self.fields = dict(fields)
        self.capacity = max(1, rows)
        self.data = {k: np.empty((self.capacity, *shape)) for k, shape in self.fields.items()}
        self.n = 0

    def row(self) -> int:
        """Index of the next row (grown as needed); the caller fills ``data[k][i]``."""
        i = self.n
        if i == self.capacity:
            self.data = {k: np.concatenate([v, np.empty_like(v)]) for k, v in self.data.items()}
            self.capacity *= 2
        self.n = i + 1
        return i

    def arrays(self) -> dict:
        return {k: v[: self.n].copy() for k, v in self.data.items()}


def _check_channel(delay_ms, packet_loss, dt):
    try:
        d, p = float(delay_ms), float(packet_loss)
    except (TypeError, ValueError):
        raise ValueError(
            f"delay_ms and packet_loss must be numbers, got {delay_ms!r}, {packet_loss!r}"
        ) from None
    if not (np.isfinite(d) and d >= 0):
        raise ValueError(f"delay_ms must be a finite number >= 0, got {delay_ms!r}")
    steps = int(round(d * 1e-3 / dt))
    if abs(steps * dt * 1e3 - d) > 1e-6:
        raise ValueError(f"delay_ms must be a multiple of the control period {dt * 1e3} ms")
    if not (np.isfinite(p) and 0.0 <= p < 1.0):
        raise ValueError(f"packet_loss must be in [0, 1), got {packet_loss!r}")
    return d, steps, p


class TeleoperationEnv(ContactEnv):
    __doc__ = __doc__

    physics = PhysicsSettings(
        dt=1e-3 / PLANT_SUBSTEPS, steps_per_control=PLANT_SUBSTEPS, solver_iterations=10
    )
    baselines = {
        "paper": "contactgym.controllers.teleoperation:make_paper",
        "paper_low_kvs": "contactgym.controllers.teleoperation:make_paper_low_kvs",
        "paper_high_kvs": "contactgym.controllers.teleoperation:make_paper_high_kvs",
        "human_operator": "contactgym.controllers.teleoperation:make_human_operator",
    }
    #: the slave's law, the "paper" baseline's, which the env runs itself with operator="agent"
    #: (named like the baselines: envs compose controllers without importing them)
    slave_law = "contactgym.controllers.teleoperation:SlaveLaw"
    reset_option_keys = frozenset({"delay_ms", "packet_loss", "surface", "start_gap"})
    camera = {"eye": (1.3, -0.9, 0.9), "target": (0.3, 0.3, 0.2), "up": (0.0, 0.0, 1.0)}
    playback_speed = 1.0

    def __init__(
        self,
        operator: str = "human",
        delay_ms: float = 0.0,
        packet_loss: float = 0.0,
        duration: float = 15.0,
        workspace_scale: float = 1.0,
        master_gains: dict | None = None,
        slave_gains: dict | None = None,
        render_mode: str | None = None,
        physics: dict | None = None,
    ):
        super().__init__(render_mode=render_mode, physics=physics)
        if operator not in ("human", "agent"):
            raise ValueError(f"operator must be 'human' or 'agent', got {operator!r}")
        self.operator = operator
        T = self.settings.control_dt
        self.delay_ms, self.delay_steps, self.packet_loss = _check_channel(delay_ms, packet_loss, T)
        if not (np.isfinite(duration) and duration > 0):
            raise ValueError(f"duration must be positive, got {duration!r}")
        self.duration = float(duration)
        if not (np.isfinite(workspace_scale) and workspace_scale > 0):
            raise ValueError(f"workspace_scale must be positive, got {workspace_scale!r}")
        self.workspace_scale = float(workspace_scale)
        master_defaults = MASTER_GAINS if operator == "human" else AGENT_MASTER_GAINS
        self.master_gains = self._merge(master_defaults, master_gains, "master_gains")
        self.slave_gains = self._merge(SLAVE_GAINS, slave_gains, "slave_gains")

        self.slave_model = AnthropomorphicModel(spatial_a465_spec(), base_xyz=SLAVE_BASE)
        self.master_model = AnthropomorphicModel(haptic_master_spec(), base_xyz=MASTER_BASE)
        self.kin_s = self.slave_model
        self.kin_m = self.master_model
        self.tip_radius = float(self.slave_model.spec.extra["tip_radius"])
        self.master_neutral = np.asarray(MASTER_BASE) + np.asarray(MASTER_NEUTRAL_LOCAL)

        self.action_space = torque_action_space(3)
        if operator == "human":
            keys = {"q": 3, "dq": 3, "force": 3, "x_ref": 3, "dx_ref": 3, "q_ref": 3}
            keys.update({"dq_ref": 3, "force_ref": 1, "time": 1})
        else:
            keys = {"q_m": 3, "dq_m": 3, "x_m": 3, "x_goal": 3, "dx_goal": 3}
            keys.update({"force_feedback": 3, "lambda_v": 1, "force_cmd": 1, "time": 1})
        self.observation_space = spaces.Dict({k: vector_box(n) for k, n in keys.items()})
        self.episode_log = {}

    @staticmethod
    def _merge(defaults, overrides, name):
        out = dict(defaults)
        if overrides is None:
            return out
        if not isinstance(overrides, dict):
            raise ValueError(f"{name} must be a dict, got {overrides!r}")
        for k, v in overrides.items():
            if k not in defaults:
                raise ValueError(f"unknown {name} key {k!r}; valid: {sorted(defaults)}")
            if not np.isfinite(float(v)) or float(v) < 0:
                raise ValueError(f"{name}[{k!r}] must be a finite number >= 0, got {v!r}")
            out[k] = float(v)
        return out

    # ----------------------------------------------------------------- episode set-up
    def _build(self, options):
        T = self.settings.control_dt
        delay_ms = options.get("delay_ms", self.delay_ms)
        loss = options.get("packet_loss", self.packet_loss)
        _, delay_steps, loss = _check_channel(delay_ms, loss, T)
        surface = surface_from_dict(options.get("surface", SPHERE))
        if not isinstance(surface, Sphere):
            raise ValueError(f"Teleoperation-v0 needs a sphere surface, got {surface.kind!r}")
        gap = options.get("start_gap", 0.0)
        if not (np.isfinite(float(gap)) and float(gap) >= 0):
            raise ValueError(f"start_gap must be a finite number >= 0, got {gap!r}")
        self.surface = surface
        self.start_point = surface.center + np.array([0.0, 0.0, surface.radius + float(gap)])
        self.map = WorkspaceMap(self.master_neutral, self.start_point, self.workspace_scale)
        self._map_floats = (tuple(self.start_point.tolist()), tuple(self.master_neutral.tolist()))
        self._map_floats += (self.workspace_scale,)

        w = self.world
        # the tip rests at Bullet's slop depth, where a rigid contact is at equilibrium
        rest = self.start_point - self.settings.contact_slop * np.array([0.0, 0.0, 1.0])
        q_s0 = self.slave_model.ik(rest)
        q_m0 = self.master_model.ik(self.master_neutral)
        self.slave = Robot(w, "a465_spatial", SLAVE_BASE, q0=q_s0)
        self.master = Robot(w, "haptic_master", MASTER_BASE, q0=q_m0)
        self.sphere_body = build_surface(w, surface, self.tip_radius, ContactParameters())
        self.sensor = ContactSensor(w, self.slave.body, self.slave.tip_link, self.sphere_body)

        rng = self.np_random
        self.ch_sm = Channel(delay_steps, loss, rng)  # slave -> master: f_e (3)
        self.ch_ms = Channel(delay_steps, loss, rng)  # master -> slave: x, dx, q, dq, k l_ds
        self.ch_sm.reset(np.zeros(3))
        x_s0 = self.start_point
        lam0 = FORCE_SCALE * HumanIntent.force(0.0)
        self.ch_ms.reset(np.concatenate([x_s0, np.zeros(3), q_s0, np.zeros(3), [lam0]]))

        self.normal0 = np.array([0.0, 0.0, 1.0])  # known approach direction (from above)
        self.master_side = MasterSide(self.kin_m, T, self.master_gains, FORCE_SCALE)
        self.master_side.reset(self.master_neutral, self.normal0)
        self.intent = HumanIntent(self.master_neutral, 0.07, 0.07)
        self.internal_slave = None
        if self.operator == "agent":
            self.internal_slave = resolve_factory(self.slave_law)(
                self.slave_model, T, self.slave_gains, self.start_point, self.normal0
            )
        self._master_tau = np.zeros(3)
        self._zeros3 = np.zeros(3)
        self._sphere = (surface.center, surface.radius)
        self._sphere_c = tuple(surface.center.tolist())
        self._human = self.operator == "human"
        rows = int(np.ceil(self.duration / T - 1e-9)) + 1
        self._log = EpisodeBuffer(self._log_fields, rows)
        self.episode_log = {}

    #: per-sample log fields and shapes (the scalars share one row write, split at episode end
    #: into ``_log_scalars``); x_m_mapped, x_goal_mapped, virtual_point, virtual_err and
    #: q_target are derived at episode end
    _log_scalars = (
        "t",
        "lambda_s",
        "force_ref",
        "force_cmd",
        "lambda_v",
        "in_contact",
        "master_contact",
    )
    _log_fields = {
        "scalars": (len(_log_scalars),),
        "q_s": (3,),
        "x_s": (3,),
        "x_ref": (3,),
        "x_target": (3,),
        "x_m": (3,),
        "x_goal_m": (3,),
        "virtual_point_m": (3,),
    }

    # -------------------------------------------------------------------- one sample
    def _observe(self):
        """Read both robots, run the master side and the channel (once per sample)."""
        T, t = self.settings.control_dt, self.world.time
        human = self._human
        q_s, dq_s = self.slave.state()
        reading = self.sensor.read()
        self._reading = reading
        q_m, dq_m = self.master.state()
        ms = self.master_side

        # slave -> master: the measured force
        f_recv = self.ch_sm.transmit(reading.force)
        ms.sense(q_m, dq_m, f_recv)  # (4.4), (4.5), (4.7)
        lam_cmd = FORCE_SCALE * HumanIntent.force(t)  # k lambda_ds (5.19)
        ms.update_force_integrals(lam_cmd)
        est = ms.estimator
        goal = self.intent.point_floats(t, est.delayed_point, est.normal)
        x_goal, dx_goal = goal[:3], goal[3:]  # plain floats
        if human:
            qd = self.kin_m.ik_velocity_floats(x_goal, dx_goal)
            w1, w2, w3 = ms.human_velocity_floats(q_m, qd[:3], qd[3:], lam_cmd)
            v1, v2, v3 = dq_m.tolist()
            # Y_m theta_m with the acceleration that gives the reduced ODE's next velocity
            accel = ((w1 - v1) / T, (w2 - v2) / T, (w3 - v3) / T)
            self._master_tau = self.master.inverse_dynamics(q_m, dq_m, accel)
        else:
            comp = self.master.inverse_dynamics(q_m, dq_m, self._zeros3)
            self._master_tau = comp + ms.feedback_torque()  # (4.15), inertia term dropped

        # master -> slave: the mapped position reference and k lambda_ds
        # WorkspaceMap.to_slave and its velocity, in plain floats from the master's FK and
        # Jacobian computed in sense()
        x_m = ms.x
        m1, m2, m3 = ms.xf
        a, b, c, d, e, f, g, h, k = ms.Jf
        v1, v2, v3 = dq_m.tolist()
        (s1, s2, s3), (c1, c2, c3), sc = self._map_floats
        x_ref = (s1 + sc * (m1 - c1), s2 + sc * (m2 - c2), s3 + sc * (m3 - c3))
        dx_ref = (
            sc * (a * v1 + b * v2 + c * v3),
            sc * (d * v1 + e * v2 + f * v3),
            sc * (g * v1 + h * v2 + k * v3),
        )
        try:
            ref = self.kin_s.ik_velocity_floats(x_ref, dx_ref)
        except (ValueError, np.linalg.LinAlgError):
            ref = (*self.ch_ms.held[6:9].tolist(), 0.0, 0.0, 0.0)  # out of reach: hold
        packet = self.ch_ms.transmit((*x_ref, *dx_ref, *ref, lam_cmd))
        self._recv = packet
        self._sample = (t, q_s, x_m, x_goal, lam_cmd, ms.lam_v, est.delayed_point, ms.contact)
        slave_obs = {
            "q": q_s,
            "dq": dq_s,
            "force": reading.force,  # a fresh array each sample (the channel holds its own copy)
            "x_ref": packet[0:3],
            "dx_ref": packet[3:6],
            "q_ref": packet[6:9],
            "dq_ref": packet[9:12],
            "force_ref": packet[12:13],
            "time": np.array([t]),
        }
        if human:
            return slave_obs
        self._slave_obs = slave_obs
        return {
            "q_m": q_m,
            "dq_m": dq_m,
            "x_m": x_m,
            "x_goal": np.array(x_goal),
            "dx_goal": np.array(dx_goal),
            "force_feedback": f_recv,
            "lambda_v": np.array([ms.lam_v]),
            "force_cmd": np.array([lam_cmd]),
            "time": np.array([t]),
        }

    def _apply_action(self, a):
        if self._human:
            self.slave.set_torques(a * self.slave_model.torque_limit)
            self.master.set_torques(self._master_tau)
            return
        o = self._slave_obs
        tau_s = self.internal_slave.torque(
            o["q"], o["dq"], o["force"], o["x_ref"], o["dx_ref"], o["force_ref"][0]
        )
        tau_s = np.clip(tau_s, -self.slave_model.torque_limit, self.slave_model.torque_limit)
        self.slave.set_torques(tau_s)
        self.master.set_torques(a * self.master_model.torque_limit + self._master_tau)

    # ------------------------------------------------------------------ task quantities
    def _after_step(self, obs):
        t, q_s, x_m, x_goal_m, lam_cmd, lam_v, delayed, master_contact = self._sample
        r = self._reading
        center, radius = self._sphere
        x_s = self.kin_s.fk(q_s)
        recv = self._recv
        x_ref = recv[0:3]
        r1, r2, r3 = x_ref.tolist()
        force_ref = float(recv[12])
        # the slave's reference projected on the true sphere (Sphere.project in plain floats)
        h1, h2, h3 = self._sphere_c
        d1, d2, d3 = r1 - h1, r2 - h2, r3 - h3
        k = radius / math.sqrt(d1 * d1 + d2 * d2 + d3 * d3)
        t1, t2, t3 = h1 + k * d1, h2 + k * d2, h3 + k * d3
        s1, s2, s3 = x_s.tolist()
        lam_s = r.normal_force
        log = self._log
        i = log.row()
        d = log.data
        d["scalars"][i] = (t, lam_s, force_ref, lam_cmd, lam_v, r.in_contact, master_contact)
        d["q_s"][i] = q_s
        d["x_s"][i] = x_s
        d["x_ref"][i] = x_ref
        d["x_target"][i] = (t1, t2, t3)
        d["x_m"][i] = x_m
        d["x_goal_m"][i] = x_goal_m
        d["virtual_point_m"][i] = delayed
        self._last_errors = (math.hypot(s1 - t1, s2 - t2, s3 - t3), abs(lam_s - force_ref))
        if not self._human:
            # the intended path, mapped and projected on the true sphere (the agent's reward)
            d_goal = self.map.to_slave(x_goal_m) - center
            x_goal = center + radius * d_goal / norm3(d_goal)
            self._goal_error = (norm3(x_s - np.array(x_goal)), abs(lam_s - lam_cmd))

    def _reward(self, obs):
        ex, ef = self._last_errors if self._human else self._goal_error
        return -ex / 0.005 - ef / 10.0

    def _task_done(self):
        return False, self.world.time >= self.duration - 1e-9

    def episode_length(self) -> int:
        return self._steps_to(self.duration)

    def _contact_info(self):
        return self._reading.in_contact, self._reading.normal_force

    def _penetration(self):
        return self._reading.penetration

    def _is_success(self):
        ex, ef = self._last_errors
        return bool(self._reading.in_contact and ef < 1.0 and ex < 1.5e-3)

    def _episode_log(self):
        log = self._log.arrays()
        scalars = log.pop("scalars")
        for k, name in enumerate(self._log_scalars):
            log[name] = scalars[:, k].copy()
        to_slave = self.map.to_slave
        center, radius = self._sphere
        log["x_m_mapped"] = to_slave(log["x_m"])
        d_goal = to_slave(log.pop("x_goal_m")) - center
        log["x_goal_mapped"] = center + radius * d_goal / np.linalg.norm(d_goal, axis=1)[:, None]
        vp = to_slave(log.pop("virtual_point_m"))
        log["virtual_point"] = vp
        log["virtual_err"] = np.abs(np.linalg.norm(vp - center, axis=1) - radius)
        q_target = np.full_like(log["x_target"], np.nan)
        ik = self.slave_model.ik
        for i, x in enumerate(log["x_target"]):
            try:
                q_target[i] = ik(x)
            except ValueError:
                pass  # out of reach: NaN
        log["q_target"] = q_target
        return log

    def _episode_metrics(self, unstable):
        log = self._episode_log()
        self.episode_log = log
        self.episode_log["channel_dropped"] = np.array(
            [self.ch_sm.dropped, self.ch_ms.dropped], float
        )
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

    def controller_context(self):
        T = self.settings.control_dt
        return {
            "operator": self.operator,
            "dt": T,
            "slave_model": self.slave_model,
            "master_model": self.master_model,
            "slave_torque_limit": self.slave_model.torque_limit.copy(),
            "master_torque_limit": self.master_model.torque_limit.copy(),
            "start_point": self.start_point.copy(),  # the known contact point (Assumption 3.1)
            "normal0": self.normal0.copy(),  # approach direction, used until a force is felt
            "surface_delay_steps": 1,  # tau = T in (4.4)/(5.1) (docs/papers.md TN10)
            "force_scale": FORCE_SCALE,
            "master_neutral": self.master_neutral.copy(),
            "workspace_scale": self.workspace_scale,
        }


def evaluation_cases(quick: bool = False) -> list[dict]:
    """The thesis's S3 run with its three k_vs values, and the channel degradation runs."""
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
    return cases


# the module docstring (Gymnasium's sections) is the env's manual
TeleoperationEnv.__doc__ = __doc__
