"""A minimal ContactEnv used to test the shared lifecycle of envs/base.py."""

import numpy as np
from gymnasium import spaces

from contactgym.controllers.base import Policy, torque_to_action
from contactgym.envs.base import ContactEnv, torque_action_space, vector_box
from contactgym.models import PlanarA465Model, Plane
from contactgym.sim import ContactSensor, PhysicsSettings, Robot, build_surface


class ToyPushEnv(ContactEnv):
    physics = PhysicsSettings(dt=1e-3, steps_per_control=2, gravity=(0.0, -9.81, 0.0))
    baselines = {"push": "tests.toy_env:PushPolicy"}
    reset_option_keys = frozenset({"force"})
    camera = {"eye": (0.4, 0.2, 1.5), "target": (0.4, 0.2, 0.0), "up": (0.0, 1.0, 0.0)}

    def __init__(self, render_mode=None, physics=None, torque_scale=1.0, episode_steps=100):
        super().__init__(render_mode=render_mode, physics=physics)
        if not (np.isfinite(torque_scale) and torque_scale > 0):
            raise ValueError("torque_scale must be positive")
        self.model = PlanarA465Model()
        self.torque_scale = float(torque_scale)
        self.episode_steps = int(episode_steps)
        self.action_space = torque_action_space(3)
        self.observation_space = spaces.Dict(
            {"q": vector_box(3), "dq": vector_box(3), "force": vector_box(3)}
        )

    def _build(self, options):
        self.force_ref = float(options.get("force", 20.0))
        self.plane = Plane.from_angle((0.482, 0.154), 60.0)
        self.x0 = np.array([0.482, 0.154, np.deg2rad(-30)])
        q0 = self.model.ik(self.x0) + self.np_random.normal(0, 1e-3, 3)
        self.robot = Robot(self.world, "a465_planar", q0=q0)
        body = build_surface(self.world, self.plane, 0.01)
        self.sensor = ContactSensor(self.world, self.robot.body, self.robot.tip_link, body)
        self._reading = self.sensor.read()
        self.forces = []

    def _apply_action(self, action):
        self.robot.set_torques(action * self.model.torque_limit * self.torque_scale)

    def _observe(self):
        q, dq = self.robot.state()
        self._reading = self.sensor.read()
        return {"q": q, "dq": dq, "force": self._reading.force}

    def _after_step(self, obs):
        self.forces.append(self._reading.normal_force)

    def _reward(self, obs):
        return -abs(self._reading.normal_force - self.force_ref)

    def _task_done(self):
        return False, self._steps >= self.episode_steps

    def _contact_info(self):
        return self._reading.in_contact, self._reading.normal_force

    def _penetration(self):
        return self._reading.penetration

    def _episode_metrics(self, unstable):
        m = super()._episode_metrics(unstable)
        m["force_final_N"] = float(self.forces[-1]) if self.forces else 0.0
        return m

    def controller_context(self):
        return {
            "model": self.model,
            "dt": self.settings.control_dt,
            "torque_limit": self.model.torque_limit * self.torque_scale,
            "start_point": self.x0.copy(),
            "force_ref": self.force_ref,
        }


class PushPolicy(Policy):
    default_gains = {"force": 20.0}
    gain_ranges = {"force": (0.0, 100.0)}

    def _reset(self, context):
        self.model = context["model"]
        self.n = np.array([-np.sin(np.pi / 3), np.cos(np.pi / 3)])  # measured at reset

    def act(self, obs):
        q = obs["q"]
        J = self.model.jacobian(q)
        F = np.zeros(3)
        F[:2] = -self.gains["force"] * self.n
        return torque_to_action(self.model.gravity(q) + J.T @ F, self.context["torque_limit"])
