"""Contact sensing: the force a robot link feels from a body, a wrist F/T sensor, sensor noise."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .bullet import pybullet


class ContactReading:
    """What the contact sensor reports, all in the world frame.

    force: total contact force on the robot link (normal plus friction), (3,); ``force_xyz``
    the same 3 floats as a tuple.
    normal_force: sum of the normal forces (>= 0), the Lagrange multiplier lambda.
    normal: unit normal pointing from the body to the robot (0 when not in contact), (3,).
    point: normal-force-weighted contact point, (3,).
    n_points: number of contact points; penetration: deepest penetration (m, >= 0).

    A reading is a value, never updated in place. The arrays ``force``, ``normal`` and
    ``point`` are built when read (a fresh array each time) from the floats the sensor kept:
    the envs' steps read the force's floats, the normal force and the penetration.
    """

    __slots__ = ("force_xyz", "normal_force", "_normal", "_point", "n_points", "penetration")

    def __init__(self, force, normal_force: float, normal, point, n_points: int, penetration):
        self.force_xyz, self.normal_force = tuple(force), normal_force
        self._normal, self._point = normal, point  # 3 floats (a tuple) or an array each
        self.n_points, self.penetration = n_points, penetration

    @property
    def force(self) -> np.ndarray:
        return np.array(self.force_xyz, dtype=float)

    @property
    def normal(self) -> np.ndarray:
        return np.array(self._normal, dtype=float)

    @property
    def point(self) -> np.ndarray:
        return np.array(self._point, dtype=float)

    @property
    def in_contact(self) -> bool:
        return self.n_points > 0 and self.normal_force > 0.0

    def __repr__(self) -> str:
        return (
            f"ContactReading(force={self.force!r}, normal_force={self.normal_force!r}, "
            f"normal={self.normal!r}, point={self.point!r}, n_points={self.n_points!r}, "
            f"penetration={self.penetration!r})"
        )


def _no_contact() -> ContactReading:
    """The reading of no contact: zeros (one instance, shared by every read without contact
    points)."""
    zeros = (0.0, 0.0, 0.0)
    return ContactReading(zeros, 0.0, zeros, zeros, 0, 0.0)


NO_CONTACT = _no_contact()


class ContactSensor:
    """Sum over ``getContactPoints(robot link, body)`` of normal and friction forces.

    PyBullet's ``contactNormalOnB`` points from B to A; with A = the robot it is the direction of
    the normal force on the robot. Lateral friction forces are reported along
    ``lateralFrictionDir1/2`` as the force on A (checked by a sliding test).
    """

    def __init__(self, world, robot_body: int, link: int, other_body: int | None = None):
        self.client = world.client
        # getContactPoints' arguments, positional (no keyword parsing per read): bodyA, bodyB,
        # linkIndexA, linkIndexB, physicsClientId, with pybullet's "any" defaults -1 and -2
        body_b = -1 if other_body is None else other_body
        self._query = (robot_body, body_b, link, -2, world.cid)
        self.robot_body = robot_body
        self.link = link
        self.other_body = other_body

    def read(self) -> ContactReading:
        points = pybullet.getContactPoints(*self._query)
        if not points:
            return NO_CONTACT
        if len(points) == 1:  # the usual case (a ball tip): plain floats, no accumulation
            c = points[0]
            fn, n, f1, d1, f2, d2 = c[9], c[7], c[10], c[11], c[12], c[13]
            force = (
                fn * n[0] + f1 * d1[0] + f2 * d2[0],
                fn * n[1] + f1 * d1[1] + f2 * d2[1],
                fn * n[2] + f1 * d1[2] + f2 * d2[2],
            )
            return ContactReading(force, max(fn, 0.0), n, c[6], 1, max(0.0, -c[8]))
        force = np.zeros(3)
        normal_sum = np.zeros(3)
        point = np.zeros(3)
        fn_total = 0.0
        depth = 0.0
        for c in points:
            n = np.asarray(c[7])
            fn = c[9]
            force += fn * n + c[10] * np.asarray(c[11]) + c[12] * np.asarray(c[13])
            normal_sum += fn * n
            point += fn * np.asarray(c[6])
            fn_total += fn
            depth = max(depth, -c[8])
        norm = np.linalg.norm(normal_sum)
        normal = normal_sum / norm if norm > 0 else np.asarray(points[0][7], float)
        point = point / fn_total if fn_total > 0 else np.asarray(points[0][6], float)
        return ContactReading(
            force.tolist(), float(max(fn_total, 0.0)), normal, point, len(points), float(depth)
        )


@dataclass
class PadForces:
    """What :class:`PadForceWindow` reports for one control period.

    force: mean contact force on each pad over the period's physics steps, pad after pad, a list
        of 3 floats per pad (world frame).
    penetration: deepest penetration seen in the period (m, >= 0; 0 before the first step).
    readings: each pad's :class:`ContactReading` after the period's last physics step.
    """

    force: list
    penetration: float
    readings: list


class PadForceWindow:
    """Contact forces of several robot pads on one body, averaged over every physics step of a
    control period (an ideal anti-aliasing filter over T_s), as a force sensor sampled once per
    period would report them.

    ``pads`` are (robot body, link) pairs. Register :meth:`pre_step` with
    :meth:`World.add_pre_step <contactgym.sim.World.add_pre_step>` after the robots; it sums the
    forces of the physics step just simulated (the first pre-step of a period has nothing new).
    :meth:`read` adds the last step's forces (through one :class:`ContactSensor` per pad), returns
    the period's :class:`PadForces` and starts the next period. ``whole_scene_query=True``, for
    scenes whose only other contacts are few, reads every pad with one query of all contacts
    instead of one query per pad (the same points in the same order; should Bullet report a
    pad-body pair with the body first, the per-pad queries are used).
    """

    def __init__(self, world, pads, other_body: int, whole_scene_query: bool = False):
        self.sensors = [ContactSensor(world, body, link, other_body) for body, link in pads]
        self.other_body = other_body
        self.whole_scene_query = bool(whole_scene_query)
        # the hot path calls pybullet directly (no BulletClient wrapping per call), with
        # positional arguments (bodyA, bodyB, linkIndexA, linkIndexB, physicsClientId; -1 and -2
        # are pybullet's "any" defaults): no keyword parsing per physics step
        self._contact_points = pybullet.getContactPoints
        self._pad_args = [(body, other_body, link, -2, world.cid) for body, link in pads]
        self._scene_args = (-1, -1, -2, -2, world.cid)  # every contact of the scene
        self._pad_index = {tuple(pad): i for i, pad in enumerate(pads)}
        self.start()

    def start(self) -> None:
        """Start a new period (nothing summed yet)."""
        self._acc = [0.0] * (3 * len(self.sensors))
        self._acc_n = 0
        self._acc_depth = 0.0
        self._substep = 0

    def pre_step(self) -> None:
        """Add the forces of the physics step just simulated (a pre-step callback)."""
        if self._substep > 0:  # the same sum as ContactSensor.read, without its bookkeeping
            acc, pads, box, get = self._acc, self._pad_index, self.other_body, self._contact_points
            if self.whole_scene_query:
                points = []
                for c in get(*self._scene_args):
                    if c[2] == box and (c[1], c[3]) in pads:
                        points.append(c)
                    elif c[1] == box and (c[2], c[4]) in pads:
                        points = [c for args in self._pad_args for c in get(*args)]
                        break
            else:
                points = [c for args in self._pad_args for c in get(*args)]
            for c in points:
                i = pads[c[1], c[3]]
                n, t1, t2 = c[7], c[11], c[13]
                fn, f1, f2 = c[9], c[10], c[12]
                acc[3 * i] += fn * n[0] + f1 * t1[0] + f2 * t2[0]
                acc[3 * i + 1] += fn * n[1] + f1 * t1[1] + f2 * t2[1]
                acc[3 * i + 2] += fn * n[2] + f1 * t1[2] + f2 * t2[2]
                if -c[8] > self._acc_depth:
                    self._acc_depth = -c[8]
            self._acc_n += 1
        self._substep += 1

    def read(self) -> PadForces:
        """The period's mean forces (after a reset, with no step yet: the current forces) and
        deepest penetration; starts the next period."""
        readings = [s.read() for s in self.sensors]
        forces = [f for r in readings for f in r.force_xyz]
        if self._substep > 0:
            acc = [a + f for a, f in zip(self._acc, forces, strict=True)]
            n = self._acc_n + 1
            forces = [v / n for v in acc]
            depth = max(self._acc_depth, *(r.penetration for r in readings))
        else:
            depth = 0.0
        self.start()
        return PadForces(forces, depth, readings)


class WristSensor:
    """Six-axis F/T at the fixed joint of a link: the force the parent exerts on the child
    (PyBullet reports it in the child link frame); returned in the world frame, (6,)."""

    def __init__(self, robot, link: int | None = None):
        self.robot = robot
        self.link = robot.tip_link if link is None else link
        robot.client.enableJointForceTorqueSensor(robot.body, self.link, True)

    def read(self) -> np.ndarray:
        c = self.robot.client
        wrench = np.asarray(c.getJointState(self.robot.body, self.link)[2], float)
        _, quat = self.robot.link_pose(self.link)
        R = np.asarray(c.getMatrixFromQuaternion(quat)).reshape(3, 3)
        return np.concatenate([R @ wrench[:3], R @ wrench[3:]])


@dataclass(frozen=True)
class ForceNoise:
    """Sensor noise: per-step Gaussian (std ``sigma`` N) plus a bias drawn once per episode
    (std ``bias_std`` N per axis) or fixed (``bias``). Draws use the env's ``np_random``."""

    sigma: float = 0.0
    bias_std: float = 0.0
    bias: tuple | None = None

    def __post_init__(self):
        for name in ("sigma", "bias_std"):
            v = getattr(self, name)
            if not (np.isfinite(v) and v >= 0):
                raise ValueError(f"ForceNoise.{name} must be a finite number >= 0, got {v!r}")

    @property
    def active(self) -> bool:
        return self.sigma > 0 or self.bias_std > 0 or self.bias is not None

    def draw_bias(self, rng: np.random.Generator, dim: int = 3) -> np.ndarray:
        if self.bias is not None:
            return np.asarray(self.bias, float).reshape(dim)
        if self.bias_std > 0:
            return rng.normal(0.0, self.bias_std, dim)
        return np.zeros(dim)

    def apply(self, force, bias, rng: np.random.Generator) -> np.ndarray:
        force = np.asarray(force, float) + bias
        if self.sigma > 0:
            force = force + rng.normal(0.0, self.sigma, force.shape)
        return force


def quantise(values, resolution: float) -> list:
    """Positions as an encoder of ``resolution`` (per count) reports them: the nearest count,
    round half to even; ``resolution`` 0 returns them unchanged. NaN/inf pass through (a blown-up
    state, which the env reports as unstable)."""
    if resolution <= 0:
        return list(values)
    out = []
    for v in values:
        try:
            out.append(round(v / resolution) * resolution)
        except (ValueError, OverflowError):
            out.append(v)
    return out
