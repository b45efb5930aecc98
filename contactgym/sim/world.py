"""World: owns one PyBullet client, the clock and the physics settings of an env."""

from __future__ import annotations

import ctypes
import functools
import math
import os
import sys
from dataclasses import asdict, dataclass, field, replace

import numpy as np

from .bullet import Client, pybullet


@dataclass(frozen=True)
class PhysicsSettings:
    """Everything that defines an env's physics, in one place (stated in each env's docstring).

    Attributes:
        dt: physics time step (s). The control period is ``dt * steps_per_control``.
        steps_per_control: physics steps per env step; torques are re-sent before each one.
        solver_iterations: constraint-solver iterations (10 is as accurate as 50 for the rigid
            contacts here, see docs/papers.md PB3).
        gravity: world gravity vector (m/s^2).
        contact_erp, global_cfm: global contact error-reduction and constraint-force mixing;
            ``None`` keeps Bullet's defaults (rigid contact). The compliant-contact route of
            docs/papers.md PB2 sets ``global_cfm = 1/B`` and ``contact_erp = K dt / B``.
        contact_slop: Bullet's allowed penetration (m).
        restitution: default 0 (restitution is unreliable for impact studies).
        extra: any further ``setPhysicsEngineParameter`` keywords.
    """

    dt: float = 1e-3
    steps_per_control: int = 1
    solver_iterations: int = 10
    gravity: tuple = (0.0, 0.0, -9.81)
    contact_erp: float | None = None
    global_cfm: float | None = None
    contact_slop: float = 1e-5
    restitution: float = 0.0
    extra: dict = field(default_factory=dict)

    @property
    def control_dt(self) -> float:
        return self.dt * self.steps_per_control

    def with_(self, **changes) -> PhysicsSettings:
        return replace(self, **changes)

    def as_dict(self) -> dict:
        return asdict(self)

    def validate(self) -> None:
        if not (np.isfinite(self.dt) and self.dt > 0):
            raise ValueError(f"physics dt must be positive, got {self.dt!r}")
        if int(self.steps_per_control) != self.steps_per_control or self.steps_per_control < 1:
            raise ValueError(
                f"steps_per_control must be a positive integer, got {self.steps_per_control!r}"
            )
        if int(self.solver_iterations) < 1:
            raise ValueError("solver_iterations must be >= 1")


class DisplayError(RuntimeError):
    """``render_mode="human"`` (the PyBullet GUI) where no display can be opened."""


def display_problem(probe: bool = True) -> str | None:
    """Why the PyBullet GUI cannot open a window here, or None when it can.

    On Linux the GUI is an X11 window: without a reachable X server pybullet's C code prints
    "cannot connect to X server" and ends the whole process (exit status 1, or a hang at exit
    once other threads run, e.g. after ``import torch``), so the server is probed first with
    ``XOpenDisplay`` (once per process and display). ``probe=False`` only checks that
    ``DISPLAY`` is set (no connection). macOS and Windows open native windows.
    """
    if not sys.platform.startswith("linux"):
        return None
    display = os.environ.get("DISPLAY", "")
    if not probe and display:
        return None
    return _x11_problem(display)


@functools.lru_cache(maxsize=8)
def _x11_problem(display: str) -> str | None:
    if not display:
        return "DISPLAY is not set (no X server)"
    try:
        x11 = ctypes.CDLL("libX11.so.6")
    except OSError:
        return "libX11.so.6, which the GUI loads, is not installed"
    x11.XOpenDisplay.restype = ctypes.c_void_p
    x11.XOpenDisplay.argtypes = [ctypes.c_char_p]
    x11.XCloseDisplay.argtypes = [ctypes.c_void_p]
    handle = x11.XOpenDisplay(display.encode())
    if not handle:
        return f"the X server at DISPLAY={display!r} cannot be reached"
    x11.XCloseDisplay(handle)
    return None


def require_display() -> None:
    """Raise :class:`DisplayError` (before any connection) where the GUI cannot open."""
    problem = display_problem()
    if problem is not None:
        raise DisplayError(
            f"render_mode='human' opens the PyBullet GUI, which needs a display, but {problem}. "
            "Headless, use render_mode='rgb_array' (one frame per render() call) or "
            "'rgb_array_list' (frames at the video rate, for RecordVideo), or run under a "
            "virtual display: xvfb-run -a python ..."
        )


class World:
    """One PyBullet client (never the global one), its clock and its bodies.

    ``gui=True`` opens the debug visualiser (render_mode "human"; :class:`DisplayError` where no
    display can be opened); otherwise DIRECT mode. Callbacks registered with
    :meth:`add_pre_step` run before every ``stepSimulation`` (the robots re-send their torques
    there).
    """

    def __init__(self, settings: PhysicsSettings, gui: bool = False):
        settings.validate()
        self.settings = settings
        self.gui = gui
        if gui:
            require_display()
        self.client = Client(pybullet.GUI if gui else pybullet.DIRECT)
        #: the client id, for hot-path calls that bypass BulletClient's per-call wrapping
        self.cid = self.client._client
        self._pre_step = []  # (robot, its torque send) or (None, callback), in order
        self._robots = []  # robots whose torque send is one of the pre-step callbacks
        self.time = 0.0
        self.physics_steps = 0
        self._closed = False
        self.configure()

    @property
    def dt(self) -> float:
        return self.settings.dt

    def configure(self) -> None:
        """(Re)apply the physics settings to the client."""
        s = self.settings
        c = self.client
        c.setGravity(*s.gravity)
        params = dict(
            fixedTimeStep=s.dt,
            numSubSteps=0,
            numSolverIterations=int(s.solver_iterations),
            deterministicOverlappingPairs=1,
            contactSlop=float(s.contact_slop),
        )
        if s.contact_erp is not None:
            params["contactERP"] = float(s.contact_erp)
        if s.global_cfm is not None:
            params["globalCFM"] = float(s.global_cfm)
        params.update(s.extra)
        c.setPhysicsEngineParameter(**params)
        if self.gui:
            c.configureDebugVisualizer(pybullet.COV_ENABLE_GUI, 0)
            # a left drag would pull bodies around (a spring force the env does not see)
            c.configureDebugVisualizer(pybullet.COV_ENABLE_MOUSE_PICKING, 0)

    def set_gui_camera(self, eye, target) -> None:
        """Point the GUI's camera from ``eye`` at ``target`` (world frame, z up)."""
        if not self.gui:
            return
        d = np.asarray(eye, float) - np.asarray(target, float)
        dist = float(np.linalg.norm(d))
        # pybullet's camera sits at target + dist (sin y cos p, -cos y cos p, -sin p)
        pitch = -math.degrees(math.asin(max(-1.0, min(1.0, d[2] / dist))))
        yaw = math.degrees(math.atan2(d[0], -d[1]))
        pitch = max(-89.9, min(89.9, pitch))  # straight down leaves the yaw undefined
        self.client.resetDebugVisualizerCamera(dist, yaw, pitch, [float(v) for v in target])

    def reset(self) -> None:
        """Remove every body and restart the clock (bodies are then re-loaded by the env)."""
        self.client.resetSimulation()
        self._pre_step.clear()
        self._robots.clear()
        self.time = 0.0
        self.physics_steps = 0
        self.configure()

    def add_pre_step(self, fn) -> None:
        self._pre_step.append((None, fn))

    def add_robot(self, robot) -> None:
        """Register a robot's torque re-send (``robot.torque_command()`` -> (body, joints,
        torques)) as a pre-step callback, in order with the others."""
        self._robots.append(robot)
        self._pre_step.append((robot, robot._send_torques))

    def load_urdf(self, path: str, base_xyz=(0, 0, 0), base_yaw: float = 0.0) -> int:
        quat = self.client.getQuaternionFromEuler([0.0, 0.0, base_yaw])
        return self.client.loadURDF(
            path,
            basePosition=list(base_xyz),
            baseOrientation=quat,
            useFixedBase=True,
            flags=pybullet.URDF_USE_INERTIA_FROM_FILE,
        )

    def set_dynamics(self, body: int, link: int = -1, **params) -> None:
        """Change a body's link dynamics (``changeDynamics`` keywords: ``lateralFriction``,
        ``restitution``, ``contactStiffness``, ...; link -1 is the base)."""
        self.client.changeDynamics(body, link, **params)

    def remove_constraint(self, constraint: int) -> None:
        """Remove a constraint made in this world (e.g. by
        :func:`~contactgym.sim.scene.add_rail_fixture`)."""
        self.client.removeConstraint(constraint)

    def base_position(self, body: int) -> tuple:
        """World position (x, y, z) of a body's base, a tuple of floats."""
        return pybullet.getBasePositionAndOrientation(body, self.cid)[0]  # id positional

    def camera_image(self, eye, target, up, width: int, height: int, fov: float = 45.0):
        """An offscreen (width x height) RGB frame, (height, width, 3) uint8, from a pinhole
        camera at ``eye`` looking at ``target`` (tiny renderer: no display needed)."""
        c = self.client
        view = c.computeViewMatrix(list(eye), list(target), list(up))
        proj = c.computeProjectionMatrixFOV(
            fov=fov, aspect=width / height, nearVal=0.01, farVal=10.0
        )
        img = c.getCameraImage(width, height, view, proj, renderer=pybullet.ER_TINY_RENDERER)
        rgba = np.reshape(np.asarray(img[2], dtype=np.uint8), (height, width, 4))
        return rgba[:, :, :3].copy()

    def step(self, n: int | None = None) -> None:
        """Advance ``n`` physics steps (default: one control period)."""
        settings = self.settings
        n = settings.steps_per_control if n is None else n
        cid = self.cid
        pre_step, robots = self._pre_step, self._robots
        step = pybullet.stepSimulation  # the client id passed positionally (cheaper to parse)
        if len(pre_step) == len(robots):  # only torque re-sends: the same calls, inlined
            send, mode = pybullet.setJointMotorControlArray, pybullet.TORQUE_CONTROL
            if len(robots) == 1:  # one arm: no loop over the commands
                body, joints, torques = robots[0].torque_command()  # fixed within the period
                for _ in range(n):
                    send(body, joints, mode, forces=torques, physicsClientId=cid)
                    step(cid)
            else:
                commands = [r.torque_command() for r in robots]
                for _ in range(n):
                    for body, joints, torques in commands:
                        send(body, joints, mode, forces=torques, physicsClientId=cid)
                    step(cid)
        else:
            # other callbacks too (a sensor's per-physics-step sum), in their order; a robot's
            # send inlined, reading its torques at the call as Robot._send_torques does
            send, mode = pybullet.setJointMotorControlArray, pybullet.TORQUE_CONTROL
            for _ in range(n):
                for robot, fn in pre_step:
                    if robot is None:
                        fn()
                    else:
                        send(
                            robot.body,
                            robot.joint_ids,
                            mode,
                            forces=robot._torque,
                            physicsClientId=cid,
                        )
                step(cid)
        self.physics_steps += n
        self.time = self.physics_steps * settings.dt

    def save(self) -> tuple[int, float, int]:
        """An in-memory snapshot (restored bitwise with :meth:`restore`)."""
        return self.client.saveState(), self.time, self.physics_steps

    def restore(self, snapshot) -> None:
        state_id, self.time, self.physics_steps = snapshot
        self.client.restoreState(stateId=state_id)

    def close(self) -> None:
        """Disconnect; safe to call more than once."""
        if not self._closed:
            self._closed = True
            try:
                self.client.disconnect()
            except pybullet.error:
                pass

    @property
    def closed(self) -> bool:
        return self._closed

    @property
    def connected(self) -> bool:
        """False once closed, or once the GUI window was closed by the person at it."""
        return not self._closed and bool(pybullet.isConnected(physicsClientId=self.cid))

    def __del__(self):
        try:
            self.close()
        except Exception:
            pass
