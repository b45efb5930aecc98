"""Surface bodies built from the constraint definitions of :mod:`contactgym.models.constraints`.

The constraint describes where the tip *centre* may go; the body is offset by the tip radius, so
that phi(tip centre) = 0 exactly when the ball touches the body. One definition serves both.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..models.constraints import Circle, Plane, Sphere


@dataclass(frozen=True)
class ContactParameters:
    """Contact properties of a surface body.

    lateral_friction: Coulomb coefficient of the body (PyBullet multiplies the two bodies').
    stiffness, damping: per-body compliant contact (both or neither; None keeps it rigid).
    """

    lateral_friction: float = 0.0
    stiffness: float | None = None
    damping: float | None = None

    def __post_init__(self):
        if (self.stiffness is None) != (self.damping is None):
            raise ValueError("contact stiffness and damping must be given together")
        if self.lateral_friction < 0 or not np.isfinite(self.lateral_friction):
            raise ValueError("lateral_friction must be a finite number >= 0")


def _quat_from_x_axis(client, n):
    """Quaternion rotating the x axis onto the unit vector n."""
    n = np.asarray(n, float)
    n3 = np.zeros(3)
    n3[: n.size] = n
    n3 /= np.linalg.norm(n3)
    x = np.array([1.0, 0.0, 0.0])
    axis = np.cross(x, n3)
    s = np.linalg.norm(axis)
    c = float(np.dot(x, n3))
    if s < 1e-12:
        return [0, 0, 0, 1] if c > 0 else [0, 0, 1, 0]
    angle = np.arctan2(s, c)
    return client.getQuaternionFromAxisAngle(list(axis / s), float(angle))


def build_surface(
    world,
    surface,
    tip_radius: float,
    contact: ContactParameters | None = None,
    planar_z: float = 0.0,
    size: float = 1.0,
    thickness: float = 0.1,
    rgba=(0.3, 0.5, 0.8, 1.0),
) -> int:
    """Create a static body for ``surface`` and return its id.

    2-D surfaces (a line, a circle) live in the x-y plane at height ``planar_z`` and are extruded
    along z; 3-D ones are placed as they are.
    """
    c = world.client
    contact = contact or ContactParameters()
    if isinstance(surface, Plane):
        n = np.zeros(3)
        n[: surface.normal.size] = surface.normal
        p = np.zeros(3)
        p[: surface.point.size] = surface.point
        if surface.point.size == 2:
            p[2] = planar_z
        centre = p - n * (tip_radius + thickness / 2)
        half = [thickness / 2, size, size]
        col = c.createCollisionShape(c.GEOM_BOX, halfExtents=half)
        vis = c.createVisualShape(c.GEOM_BOX, halfExtents=half, rgbaColor=list(rgba))
        orn = _quat_from_x_axis(c, n)
    elif isinstance(surface, Circle):
        r = surface.radius - tip_radius
        if r <= 0:
            raise ValueError("circle radius must exceed the tip radius")
        centre = np.array([surface.center[0], surface.center[1], planar_z])
        col = c.createCollisionShape(c.GEOM_CYLINDER, radius=r, height=2 * size)
        vis = c.createVisualShape(c.GEOM_CYLINDER, radius=r, length=2 * size, rgbaColor=list(rgba))
        orn = [0, 0, 0, 1]
    elif isinstance(surface, Sphere):
        r = surface.radius - tip_radius
        if r <= 0:
            raise ValueError("sphere radius must exceed the tip radius")
        centre = np.asarray(surface.center, float)
        col = c.createCollisionShape(c.GEOM_SPHERE, radius=r)
        vis = c.createVisualShape(c.GEOM_SPHERE, radius=r, rgbaColor=list(rgba))
        orn = [0, 0, 0, 1]
    else:
        raise ValueError(f"cannot build a body for {surface!r}")
    body = c.createMultiBody(
        baseMass=0.0,
        baseCollisionShapeIndex=col,
        baseVisualShapeIndex=vis,
        basePosition=list(centre),
        baseOrientation=list(orn),
    )
    kwargs = dict(
        lateralFriction=contact.lateral_friction,
        restitution=0.0,
        linearDamping=0.0,
        angularDamping=0.0,
    )
    if contact.stiffness is not None:
        kwargs.update(
            contactStiffness=float(contact.stiffness), contactDamping=float(contact.damping)
        )
    c.changeDynamics(body, -1, **kwargs)
    return body
