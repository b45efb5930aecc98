"""Drive the teleoperation master yourself: ``python -m contactgym.teleop``.

Teleoperation-v0 with ``operator="agent"``: the env runs the slave law (4.11)-(4.14) of the
``paper`` baseline on the unknown sphere, with its gains, and the action is the operator's torque
on the master. The person's input device (:mod:`contactgym.devices`) gives the point their hand
pulls the master's tip towards; the ``human_operator`` baseline (the thesis's human model
(4.8)-(4.10)) turns it into that torque, so along the surface normal the master still follows
the reflected slave force and the commanded force 2 + sin t (x10 at the slave). The scene shows
the reflected force at the master, the virtual surface the master feels (the tangent plane at
its tip and the trace it leaves while in contact) and the device's target.

:func:`teleoperate` is the loop, for any device; the command line opens the PyBullet GUI with
the keyboard and mouse (``--help`` lists the keys) or plays the scripted path (``--scripted``,
``--headless`` without a window).
"""

from __future__ import annotations

import argparse
import sys

import gymnasium as gym
import numpy as np

from . import make_baseline
from .devices import KeyboardMouseDevice, MasterDevice, ScriptedDevice
from .sim import DebugDraw, DisplayError, SimulatorError

ENV_ID = "contactgym/Teleoperation-v0"
CONTACT_FORCE = 0.05  # N: below this the received force carries no surface normal


def make_env(render_mode: str | None = "human", **kwargs) -> gym.Env:
    """Teleoperation-v0 with the operator outside the env (``operator="agent"``); ``kwargs`` are
    the env's other arguments (``duration``, ``delay_ms``, ``packet_loss``, ...). The session
    ends at ``duration`` or when the operator quits, so no registry ``TimeLimit`` applies."""
    return gym.make(
        ENV_ID, operator="agent", render_mode=render_mode, max_episode_steps=-1, **kwargs
    )


class TeleopScene:
    """Debug drawings of a teleoperation session, redrawn every ``period`` s of simulated time.

    - ``"reflected"``: the slave force received at the master, drawn from the master's tip
      (``master_scale`` m per N);
    - ``"plane/0..3"``: the virtual surface at the master's tip, a square of ``2 patch`` m
      perpendicular to the received force (hidden without contact);
    - ``"trace/i"``: the master tip's path while in contact, the virtual surface traced so far
      (the last ``trace`` segments);
    - ``"target/0..1"``: a cross at the device's target; ``"forces"``: the numbers.
    """

    def __init__(self, env, period=1 / 30, master_scale=0.002, patch=0.02, trace=300):
        self.env = env.unwrapped
        self.draw = DebugDraw(self.env.world)
        self.period, self.master_scale, self.patch, self.trace = period, master_scale, patch, trace
        self._next = 0.0
        self._segment = 0
        self._last = None

    def update(self, obs, command) -> None:
        t = float(obs["time"][0])
        if t < self._next:
            return
        self._next = t + self.period
        d = self.draw
        x_m, f = obs["x_m"], obs["force_feedback"]
        mag = float(np.linalg.norm(f))
        d.line("reflected", x_m, x_m + self.master_scale * f, (0.9, 0.1, 0.1), 3.0)
        corners = [x_m] * 4
        if mag > CONTACT_FORCE:
            n = f / mag
            u = np.cross(n, [1.0, 0.0, 0.0] if abs(n[0]) < 0.9 else [0.0, 1.0, 0.0])
            u *= self.patch / np.linalg.norm(u)
            w = np.cross(n, u)
            corners = [x_m + u + w, x_m - u + w, x_m - u - w, x_m + u - w]
            if self._last is not None and np.linalg.norm(x_m - self._last) > 1e-3:
                name = f"trace/{self._segment % self.trace}"
                d.line(name, self._last, x_m, (0.1, 0.3, 0.9), 2.0)
                self._segment += 1
            if self._last is None or np.linalg.norm(x_m - self._last) > 1e-3:
                self._last = x_m.copy()
        else:
            self._last = None
        for i in range(4):
            d.line(f"plane/{i}", corners[i], corners[(i + 1) % 4], (0.2, 0.6, 1.0), 1.5)
        p = np.array([command.point[0], command.point[1], x_m[2]])  # on the tip's height
        for i, axis in enumerate(([0.006, 0.0, 0.0], [0.0, 0.006, 0.0])):
            d.line(f"target/{i}", p - axis, p + axis, (0.0, 0.6, 0.0), 2.0)
        d.text(
            "forces",
            f"t {t:5.1f} s   reflected {mag:5.1f} N   virtual {obs['lambda_v'][0]:5.1f} N   "
            f"commanded {obs['force_cmd'][0]:5.1f} N",
            self.env.master_neutral + np.array([0.0, 0.0, 0.15]),
        )


def teleoperate(env, device: MasterDevice, *, seed: int | None = 0, scene: bool = True):
    """Run one session with ``device`` at the master of ``env`` (from :func:`make_env`) until
    the episode ends (``duration``), the device quits or the GUI window is closed.

    Returns the last step's ``info`` (``info["episode_metrics"]`` when the episode ran to its
    end; the time series are then in ``env.unwrapped.episode_log``) and the scene (None without).
    """
    base = env.unwrapped
    if getattr(base, "operator", None) != "agent":
        raise ValueError(
            "teleoperate drives the master of Teleoperation-v0 with operator='agent' "
            "(contactgym.teleop.make_env builds one)"
        )
    obs, info = env.reset(seed=seed)
    hand = make_baseline(env, "human_operator")
    hand.reset(seed=seed)
    device.reset(base.master_neutral)
    view = TeleopScene(env) if scene else None
    try:
        while True:
            command = device.read(obs)
            if command.quit:
                break
            if view is not None:
                view.update(obs, command)
            goal = {**obs, "x_goal": command.point, "dx_goal": command.velocity}
            obs, _, terminated, truncated, info = env.step(hand(goal))
            if terminated or truncated:
                break
    except SimulatorError:
        if base.world.connected:
            raise
        # the person closed the window: the session ends there
    return info, view


KEYS = """\
keys and mouse (click into the PyBullet window first):
  arrow keys       move the master's target on the ground plane (up: away from the camera)
  left-drag        pull the target to the point under the cursor
  r                back to the neutral point
  q, Esc           quit (closing the window quits too)
  Ctrl + drag, wheel  PyBullet's own camera controls

The slave runs the paper's slave law (the 'paper' baseline); your hand is the thesis's human
model, which keeps the commanded force 2 + sin t (x10 at the slave) along the surface normal.
Red: the reflected force at the master; light blue: the virtual surface at the master's tip;
blue: its trace; green: your target.
"""


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(
        prog="python -m contactgym.teleop",
        description="Drive the master of Teleoperation-v0 yourself, in the PyBullet GUI, while "
        "the slave follows on the unknown sphere.",
        epilog=KEYS,
        formatter_class=argparse.RawDescriptionHelpFormatter,
    )
    parser.add_argument(
        "--duration", type=float, help="session length, s (default 120; 5 with --scripted)"
    )
    parser.add_argument("--delay-ms", type=float, default=0.0, help="channel delay each way, ms")
    parser.add_argument("--packet-loss", type=float, default=0.0, help="packet drop probability")
    parser.add_argument("--workspace-scale", type=float, default=1.0, help="slave m per master m")
    parser.add_argument("--speed", type=float, default=0.03, help="arrow-key speed, m/s")
    parser.add_argument(
        "--scripted", action="store_true", help="play a scripted L-shaped path instead"
    )
    parser.add_argument(
        "--headless", action="store_true", help="no window (with --scripted): print the metrics"
    )
    args = parser.parse_args(argv)
    if args.headless and not args.scripted:
        parser.error("--headless has no window to read keys from: add --scripted")
    duration = args.duration if args.duration is not None else (5.0 if args.scripted else 120.0)
    try:
        env = make_env(
            render_mode=None if args.headless else "human",
            duration=duration,
            delay_ms=args.delay_ms,
            packet_loss=args.packet_loss,
            workspace_scale=args.workspace_scale,
        )
    except (DisplayError, ValueError) as e:
        print(f"{parser.prog}: error: {e}", file=sys.stderr)
        return 2
    device = ScriptedDevice() if args.scripted else KeyboardMouseDevice(env, speed=args.speed)
    if not args.scripted:
        print("Driving the master: arrow keys or left-drag in the PyBullet window; q quits.")
    try:
        info, _ = teleoperate(env, device)
    except KeyboardInterrupt:
        info = None
    finally:
        env.close()
    metrics = (info or {}).get("episode_metrics")
    if metrics is None:
        t = (info or {}).get("time")
        print("stopped" + (f" at t = {t:.1f} s" if t is not None else ""))
        return 0
    print(
        f"{duration:g} s: slave vs mapped master max {metrics['master_slave_err_max_mm']:.2f} mm, "
        f"reflected vs slave force (last 20 %) max {metrics['transparency_err_final_N']:.2f} N, "
        f"contact losses {metrics['contact_losses']}"
    )
    return 0


if __name__ == "__main__":
    sys.exit(main())
