"""Robot: a URDF-backed arm in torque mode (joint ids, state, torques, PyBullet's own model)."""

from __future__ import annotations

import numpy as np

from ..models.urdf import urdf_path
from .bullet import pybullet
from .world import World


class Robot:
    """A fixed-base robot loaded from ``assets/<name>.urdf`` into a :class:`World`.

    On load: inertia from the file, the default velocity motors disabled (they act as brakes),
    the default linear/angular link damping (0.04) zeroed, and the tip link's lateral friction set.
    The torque set with :meth:`set_torques` is re-sent before every physics step (a torque command
    lasts one ``stepSimulation`` in PyBullet).
    """

    def __init__(
        self,
        world: World,
        name: str,
        base_xyz=(0, 0, 0),
        base_yaw: float = 0.0,
        q0=None,
        tip_friction: float = 0.0,
    ):
        self.world = world
        self.client = world.client
        self.cid = world.cid
        self.name = name
        self.body = world.load_urdf(urdf_path(name), base_xyz, base_yaw)
        c = self.client
        self.joint_ids = [
            j
            for j in range(c.getNumJoints(self.body))
            if c.getJointInfo(self.body, j)[2] != pybullet.JOINT_FIXED
        ]
        self.n = len(self.joint_ids)
        self.tip_link = c.getNumJoints(self.body) - 1
        self.damping = np.array([c.getJointInfo(self.body, j)[6] for j in self.joint_ids])
        c.setJointMotorControlArray(
            self.body, self.joint_ids, pybullet.VELOCITY_CONTROL, forces=[0.0] * self.n
        )
        for link in range(-1, c.getNumJoints(self.body)):
            c.changeDynamics(self.body, link, linearDamping=0.0, angularDamping=0.0)
        self.set_dynamics(lateralFriction=tip_friction, restitution=0.0)
        self._torque = [0.0] * self.n
        self._zero = [0.0] * self.n
        world.add_robot(self)
        if q0 is not None:
            self.reset_state(q0)

    def set_dynamics(self, link: int | None = None, **params) -> None:
        """Change a link's dynamics (default: the tip), see :meth:`World.set_dynamics`."""
        self.world.set_dynamics(self.body, self.tip_link if link is None else link, **params)

    def set_joint_damping(self, damping) -> None:
        """Set the movable joints' viscous damping D (N m s/rad, one per joint), in the
        simulation and in the D dq that :meth:`inverse_dynamics` adds, which stay in step."""
        damping = np.array(damping, float)
        if damping.shape != (self.n,) or not np.all(np.isfinite(damping) & (damping >= 0)):
            raise ValueError(f"damping must be {self.n} finite values >= 0, got {damping}")
        for j, d in zip(self.joint_ids, damping.tolist(), strict=True):
            self.set_dynamics(link=j, jointDamping=d)
        self.damping = damping

    # ------------------------------------------------------------------ state
    def reset_state(self, q, dq=None) -> None:
        dq = np.zeros(self.n) if dq is None else dq
        for j, qi, dqi in zip(self.joint_ids, q, dq, strict=True):
            self.client.resetJointState(self.body, j, float(qi), float(dqi))

    def state(self) -> tuple[np.ndarray, np.ndarray]:
        """Joint positions and velocities, (n,) each."""
        states = pybullet.getJointStates(self.body, self.joint_ids, self.cid)  # id positional
        return np.array([s[0] for s in states]), np.array([s[1] for s in states])

    def state_lists(self) -> tuple[list, list]:
        """:meth:`state` as two lists of floats (for hot paths that compute on floats)."""
        states = pybullet.getJointStates(self.body, self.joint_ids, self.cid)
        return [s[0] for s in states], [s[1] for s in states]

    def set_torques(self, tau) -> None:
        """The joint torques (N m or N) re-sent before every physics step until the next call:
        an array, a fresh list of floats (kept as it is, not copied) or another sequence."""
        if type(tau) is list:
            self._torque = tau
        elif type(tau) is np.ndarray:
            self._torque = tau.astype(np.float64, copy=False).tolist()
        else:
            self._torque = [float(t) for t in tau]

    @property
    def torques(self) -> np.ndarray:
        return np.array(self._torque)

    def torque_command(self) -> tuple:
        """(body, joint ids, torques) of the torque command re-sent before every physics step."""
        return self.body, self.joint_ids, self._torque

    def _send_torques(self) -> None:
        pybullet.setJointMotorControlArray(
            self.body,
            self.joint_ids,
            pybullet.TORQUE_CONTROL,
            forces=self._torque,
            physicsClientId=self.cid,
        )

    def link_pose(self, link: int | None = None):
        """World position (3,) and quaternion (4,) of a link's URDF frame (default: the tip)."""
        link = self.tip_link if link is None else link
        s = self.client.getLinkState(self.body, link, computeForwardKinematics=1)
        return np.array(s[4]), np.array(s[5])

    def link_velocity(self, link: int | None = None):
        """World linear and angular velocity of a link's COM frame (the tip has no COM offset)."""
        link = self.tip_link if link is None else link
        s = self.client.getLinkState(
            self.body, link, computeLinkVelocity=1, computeForwardKinematics=1
        )
        return np.array(s[6]), np.array(s[7])

    # ------------------------------------------------- PyBullet's model (for tests/oracles)
    def mass_matrix(self, q) -> np.ndarray:
        return np.array(self.client.calculateMassMatrix(self.body, [float(v) for v in q]))

    def inverse_dynamics(self, q, dq, ddq) -> np.ndarray:
        """PyBullet's inverse dynamics plus the URDF joint damping D dq, which it omits."""
        dq = np.asarray(dq, float).tolist()
        tau = pybullet.calculateInverseDynamics(
            self.body,
            np.asarray(q, float).tolist(),
            dq,
            np.asarray(ddq, float).tolist(),
            physicsClientId=self.cid,  # by keyword: the fifth positional argument is flags
        )
        # tau + D dq joint by joint on floats: numpy's two roundings, without its per-call cost
        return np.array([t + d * v for t, d, v in zip(tau, self.damping.tolist(), dq, strict=True)])

    def gravity(self, q) -> np.ndarray:
        return self.inverse_dynamics(q, np.zeros(self.n), np.zeros(self.n))

    def coriolis(self, q, dq) -> np.ndarray:
        """C(q, dq) dq (without damping)."""
        return (
            self.inverse_dynamics(q, dq, np.zeros(self.n))
            - self.gravity(q)
            - self.damping * np.asarray(dq, float)
        )

    def jacobian(self, q, link: int | None = None, point=(0.0, 0.0, 0.0)):
        """Geometric Jacobian (6, n) of a point in a link's frame, world axes."""
        link = self.tip_link if link is None else link
        z = [0.0] * self.n
        lin, ang = self.client.calculateJacobian(
            self.body, link, list(point), [float(v) for v in q], z, z
        )
        return np.vstack([np.array(lin), np.array(ang)])
