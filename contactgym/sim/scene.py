"""Scene bodies besides robots and surfaces: boxes (objects, tables) and fixture constraints."""

from __future__ import annotations

from .bullet import pybullet


def add_box(
    world, half_extents, position, mass: float = 0.0, rgba=(0.5, 0.5, 0.5, 1.0), **dynamics
):
    """Create a box body (``mass`` 0: static) centred at ``position`` (world frame) and return
    its id; ``dynamics`` are ``changeDynamics`` keywords of its base (e.g. ``lateralFriction``),
    applied once it exists."""
    c = world.client
    half = [float(h) for h in half_extents]
    col = c.createCollisionShape(pybullet.GEOM_BOX, halfExtents=half)
    vis = c.createVisualShape(pybullet.GEOM_BOX, halfExtents=half, rgbaColor=list(rgba))
    body = c.createMultiBody(
        baseMass=float(mass),
        baseCollisionShapeIndex=col,
        baseVisualShapeIndex=vis,
        basePosition=list(position),
    )
    if dynamics:
        world.set_dynamics(body, -1, **dynamics)
    return body


def add_rail_fixture(world, body: int, position, axis=(1.0, 0.0, 0.0)) -> int:
    """Hold ``body``'s base at ``position`` on a rail to the world that leaves it free to slide
    along ``axis`` (world frame); returns the constraint id, for
    :meth:`~contactgym.sim.World.remove_constraint`."""
    return world.client.createConstraint(
        body, -1, -1, -1, pybullet.JOINT_PRISMATIC, list(axis), [0, 0, 0], list(position)
    )
