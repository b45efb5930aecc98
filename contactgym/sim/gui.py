"""The GUI's interactive side: lines and text drawn in the scene, keyboard, mouse and camera.

In DIRECT mode PyBullet draws nothing and reports no input; :class:`DebugDraw` still records
the geometry it was asked for (``shapes``) and :class:`GuiInput` reports an idle device, so code
that draws and reads runs unchanged headless (and is tested there).
"""

from __future__ import annotations

from typing import NamedTuple

import numpy as np

from .bullet import SimulatorError, pybullet

KEY_UP, KEY_DOWN = pybullet.B3G_UP_ARROW, pybullet.B3G_DOWN_ARROW
KEY_LEFT, KEY_RIGHT = pybullet.B3G_LEFT_ARROW, pybullet.B3G_RIGHT_ARROW
KEY_ESCAPE = 27


class DebugDraw:
    """Named debug lines and texts in a world's GUI; drawing a name again moves that item
    (PyBullet replaces it in place, no flicker, no pile-up of items).

    ``shapes[name]`` holds the last geometry drawn under each name: ``(start, end)`` for a line,
    ``(text, position)`` for a text.
    """

    def __init__(self, world):
        self.world = world
        self.shapes: dict = {}
        self._ids: dict = {}

    def _draw(self, name, add, *args, **kwargs) -> None:
        if not self.world.gui:
            return
        if name in self._ids:
            kwargs["replaceItemUniqueId"] = self._ids[name]
        self._ids[name] = add(*args, **kwargs)

    def line(self, name: str, start, end, color, width: float = 2.0) -> None:
        start, end = [float(v) for v in start], [float(v) for v in end]
        self.shapes[name] = (tuple(start), tuple(end))
        c = self.world.client
        self._draw(name, c.addUserDebugLine, start, end, list(color), lineWidth=width)

    def text(self, name: str, text: str, position, color=(0.0, 0.0, 0.0), size=1.2) -> None:
        position = [float(v) for v in position]
        self.shapes[name] = (text, tuple(position))
        c = self.world.client
        self._draw(name, c.addUserDebugText, text, position, list(color), textSize=size)

    def clear(self) -> None:
        """Remove every item drawn through this object."""
        if self.world.gui:
            for item in self._ids.values():
                self.world.client.removeUserDebugItem(item)
        self._ids.clear()
        self.shapes.clear()


class InputState(NamedTuple):
    """What the GUI reported since the last poll."""

    held: frozenset  #: keys down now (PyBullet key codes: ``ord("r")``, ``KEY_UP``, ...)
    pressed: frozenset  #: keys pressed since the last poll
    mouse: tuple | None  #: last known cursor position (x, y) in window pixels
    dragging: bool  #: left mouse button down
    closed: bool  #: the GUI window is gone


class GuiInput:
    """Keyboard, mouse and camera of a world's GUI (an idle device in DIRECT mode)."""

    def __init__(self, world):
        self.world = world
        self._mouse = None
        self._dragging = False

    def poll(self) -> InputState:
        if not self.world.gui:
            return InputState(frozenset(), frozenset(), None, False, False)
        c = self.world.client
        try:
            keys = c.getKeyboardEvents()
            mouse = c.getMouseEvents()
        except SimulatorError:  # the window was closed
            return InputState(frozenset(), frozenset(), None, False, True)
        held = frozenset(k for k, s in keys.items() if s & pybullet.KEY_IS_DOWN)
        pressed = frozenset(k for k, s in keys.items() if s & pybullet.KEY_WAS_TRIGGERED)
        for kind, x, y, button, state in mouse:
            self._mouse = (float(x), float(y))
            if kind == pybullet.MOUSE_BUTTON_EVENT and button == 0:
                self._dragging = bool(state & pybullet.KEY_IS_DOWN)
        return InputState(held, pressed, self._mouse, self._dragging, False)

    def _camera(self):
        w, h, view, proj = self.world.client.getDebugVisualizerCamera()[:4]
        # column-major 4x4 matrices
        return w, h, np.reshape(view, (4, 4)).T, np.reshape(proj, (4, 4)).T

    def ground_axes(self) -> tuple[np.ndarray, np.ndarray]:
        """Unit vectors (x, y, 0) of the screen's "up" and "right" laid on the ground: arrow-key
        directions that match what the person sees."""
        _, _, view, _ = self._camera()
        right, up, back = view[0, :3], view[1, :3], view[2, :3]
        forward = -back if abs(back[2]) < 0.95 else up  # looking straight down: screen up
        axes = []
        for v in (forward, right):
            v = np.array([v[0], v[1], 0.0])
            axes.append(v / max(np.linalg.norm(v), 1e-9))
        return axes[0], axes[1]

    def cursor_ray(self, x: float, y: float) -> tuple[np.ndarray, np.ndarray]:
        """(origin, unit direction) of the ray through window pixel (x, y), world frame."""
        w, h, view, proj = self._camera()
        inv = np.linalg.inv(proj @ view)
        ndc = (2.0 * x / w - 1.0, 1.0 - 2.0 * y / h)
        near = inv @ np.array([ndc[0], ndc[1], -1.0, 1.0])
        far = inv @ np.array([ndc[0], ndc[1], 1.0, 1.0])
        near, far = near[:3] / near[3], far[:3] / far[3]
        d = far - near
        return near, d / np.linalg.norm(d)
