"""The simulation layer: contact force read back equals the force the robot feels, gravity
compensation holds, sensing conventions, noise, determinism, client isolation."""

import numpy as np
import pybullet
import pytest

from contactgym.models import PlanarA465Model, Plane, Sphere
from contactgym.models.arms import ROBOTS
from contactgym.sim import (
    ContactParameters,
    ContactSensor,
    ForceNoise,
    PhysicsSettings,
    Robot,
    World,
    WristSensor,
    build_surface,
)

PLANAR = PhysicsSettings(dt=1e-3, gravity=(0.0, -9.81, 0.0))


def _push(world, robot, model, sensor, x0, normal, force, steps=1500, hold_orientation=None):
    """J^T f + g(q): push ``force`` N along -normal, with a tangential PD that leaves the normal
    component untouched. Returns the sensor reading at the end."""
    n = np.asarray(normal, float)
    Pt = np.eye(n.size) - np.outer(n, n)
    for _ in range(steps):
        q, dq = robot.state()
        x, J = model.fk(q), model.jacobian(q)
        xd = J @ dq
        F = np.zeros(J.shape[0])
        k = n.size
        F[:k] = -force * n + Pt @ (2000.0 * (x0[:k] - x[:k]) - 100.0 * xd[:k])
        if hold_orientation is not None:
            F[k:] = 50.0 * (hold_orientation - x[k:]) - 5.0 * xd[k:]
        robot.set_torques(model.gravity(q) + J.T @ F)
        world.step()
    return sensor.read()


@pytest.mark.parametrize("force", [5.0, 20.0, 60.0])
def test_static_push_on_plane_reads_commanded_force(force):
    model = PlanarA465Model()
    world = World(PLANAR)
    plane = Plane.from_angle((0.482, 0.154), 60.0)
    x0 = np.array([0.482, 0.154, np.deg2rad(-30)])
    robot = Robot(world, "a465_planar", q0=model.ik(x0))
    body = build_surface(world, plane, model.spec.extra["tip_radius"])
    sensor = ContactSensor(world, robot.body, robot.tip_link, body)
    reading = _push(world, robot, model, sensor, x0, plane.normal, force, hold_orientation=x0[2:])
    assert reading.normal_force == pytest.approx(force, rel=1e-3)
    np.testing.assert_allclose(reading.normal[:2], plane.normal, atol=1e-6)
    np.testing.assert_allclose(reading.force[:2], force * plane.normal, rtol=1e-3, atol=1e-3)
    # the tip centre sits on the constraint (Bullet's 1e-5 m slop aside)
    assert abs(plane.phi(model.fk(robot.state()[0]))) < 5e-5
    # the wrist F/T sensor sees the same force (tip mass is 0): parent-on-child = -contact
    wrench = WristSensor(robot).read()
    world.step()
    np.testing.assert_allclose(
        -WristSensor(robot).read()[:3], sensor.read().force, rtol=1e-3, atol=1e-3
    )
    assert wrench.shape == (6,)
    world.close()


def test_static_push_on_sphere_reads_commanded_force():
    model = ROBOTS["a465_spatial"][1]()
    world = World(PhysicsSettings(dt=1e-3))
    sphere = Sphere(np.array([0.45, 0.0, 0.1]), 0.15)
    x0 = np.array([0.45, 0.0, 0.25])
    robot = Robot(world, "a465_spatial", q0=model.ik(x0))
    body = build_surface(world, sphere, model.spec.extra["tip_radius"])
    sensor = ContactSensor(world, robot.body, robot.tip_link, body)
    reading = _push(world, robot, model, sensor, x0, sphere.grad(x0), 20.0)
    assert reading.normal_force == pytest.approx(20.0, rel=1e-3)
    np.testing.assert_allclose(reading.normal, [0, 0, 1], atol=1e-6)
    world.close()


def test_no_contact_reads_zero():
    model = PlanarA465Model()
    world = World(PLANAR)
    plane = Plane.from_angle((0.482, 0.154), 60.0)
    robot = Robot(world, "a465_planar", q0=model.ik([0.45, 0.25, 0.0]))
    body = build_surface(world, plane, 0.01)
    world.step()
    r = ContactSensor(world, robot.body, robot.tip_link, body).read()
    assert not r.in_contact and r.normal_force == 0.0 and np.all(r.force == 0.0)
    world.close()


def test_friction_force_opposes_sliding():
    """With mu > 0 the reported tangential force on the tip opposes the tip's motion."""
    model = PlanarA465Model()
    world = World(PLANAR)
    plane = Plane(np.array([0.5, 0.2]), np.array([0.0, 1.0]))
    x0 = np.array([0.45, 0.2, -np.pi / 2])
    robot = Robot(world, "a465_planar", q0=model.ik(x0), tip_friction=1.0)
    body = build_surface(world, plane, 0.01, ContactParameters(lateral_friction=0.3))
    sensor = ContactSensor(world, robot.body, robot.tip_link, body)
    tangential = []
    for k in range(800):
        q, dq = robot.state()
        x, J = model.fk(q), model.jacobian(q)
        v = J @ dq
        target_x = 0.45 + 0.1 * min(k / 800, 1.0)  # slide +x at 0.1 m/s
        F = np.array(
            [3000 * (target_x - x[0]) - 200 * (v[0] - 0.125), -20.0, 50 * (x0[2] - x[2]) - 5 * v[2]]
        )
        robot.set_torques(model.gravity(q) + J.T @ F)
        world.step()
        if k > 200:
            reading = sensor.read()
            tangential.append((reading.force[0], reading.normal_force, v[0]))
    f, fn, v = np.array(tangential).T
    moving = v > 0.02
    assert moving.mean() > 0.5
    assert np.all(f[moving] < 0), "friction on the robot must oppose +x motion"
    # Coulomb: |f_t| = mu fn while sliding, mu = 0.3 * 1.0 (PyBullet multiplies the bodies')
    np.testing.assert_allclose(-f[moving] / fn[moving], 0.3, rtol=0.02)
    world.close()


@pytest.mark.parametrize("name", sorted(ROBOTS))
def test_gravity_compensation_holds_still_for_5s(name):
    spec_fn, model_fn = ROBOTS[name]
    model = model_fn()
    world = World(PhysicsSettings(dt=1e-3, gravity=spec_fn().gravity))
    rng = np.random.default_rng(1)
    q0 = (
        rng.uniform(-0.2, 0.2, model.n)
        if name in ("drillbot", "slider")
        else rng.uniform(-1.5, 1.5, model.n)
    )
    robot = Robot(world, name, q0=q0)
    for _ in range(5000):
        q, _ = robot.state()
        robot.set_torques(model.gravity(q))
        world.step()
    q, dq = robot.state()
    assert np.max(np.abs(q - q0)) < 1e-6
    # and without compensation the arm does move (the test can fail)
    if np.any(model.gravity(q0) != 0):
        robot.set_torques(np.zeros(model.n))
        world.step(200)
        assert np.max(np.abs(robot.state()[0] - q0)) > 1e-3
    world.close()


def test_noise_model_uses_given_rng_and_is_seeded():
    noise = ForceNoise(sigma=0.5, bias_std=1.0)
    a = np.random.default_rng(3)
    b = np.random.default_rng(3)
    bias_a, bias_b = noise.draw_bias(a), noise.draw_bias(b)
    np.testing.assert_array_equal(bias_a, bias_b)
    samples = np.array([noise.apply(np.zeros(3), bias_a, a) for _ in range(4000)])
    np.testing.assert_allclose(samples.mean(0), bias_a, atol=0.05)
    np.testing.assert_allclose(samples.std(0), 0.5, rtol=0.1)
    assert not ForceNoise().active
    with pytest.raises(ValueError):
        ForceNoise(sigma=-1.0)


def _scripted_rollout(seed):
    model = PlanarA465Model()
    world = World(PLANAR)
    plane = Plane.from_angle((0.482, 0.154), 60.0)
    robot = Robot(world, "a465_planar", q0=model.ik([0.482, 0.154, np.deg2rad(-30)]))
    body = build_surface(world, plane, 0.01)
    sensor = ContactSensor(world, robot.body, robot.tip_link, body)
    rng = np.random.default_rng(seed)
    out = []
    for _ in range(300):
        q, dq = robot.state()
        robot.set_torques(model.gravity(q) + rng.normal(0, 5.0, 3))
        world.step()
        out.append(np.concatenate([q, dq, sensor.read().force]))
    world.close()
    return np.array(out)


def test_seeded_scripted_rollout_is_bitwise_repeatable():
    a, b = _scripted_rollout(7), _scripted_rollout(7)
    assert np.array_equal(a, b)
    assert not np.array_equal(a, _scripted_rollout(8))


def test_world_owns_its_client_and_save_restore():
    w1, w2 = World(PLANAR), World(PLANAR)
    assert w1.client._client != w2.client._client
    model = PlanarA465Model()
    r1 = Robot(w1, "a465_planar", q0=[0.3, -0.5, 0.1])
    snap = w1.save()
    w1.step(100)
    q_after = r1.state()[0]
    w1.restore(snap)
    w1.step(100)
    assert np.array_equal(r1.state()[0], q_after)
    assert model.n == 3
    w1.close()
    w1.close()  # idempotent
    assert w1.closed
    assert not pybullet.isConnected(w1.cid) and pybullet.isConnected(w2.cid)
    w2.close()


def test_every_query_goes_to_its_own_worlds_client():
    """A robot in a second world (client id 1 or more) reads its own state and inverse dynamics,
    not the first world's: the client id reaches each PyBullet call (passed positionally where
    the signature allows, by keyword where it does not: calculateInverseDynamics' fifth
    positional argument is its flags)."""
    worlds = [World(PLANAR), World(PLANAR)]
    q0s = ([0.3, -0.5, 0.1], [0.9, -1.2, 0.4])
    robots = [Robot(w, "a465_planar", q0=q0) for w, q0 in zip(worlds, q0s, strict=True)]
    assert worlds[1].cid != worlds[0].cid
    dq, ddq = [0.1, -0.2, 0.3], [1.0, 0.5, -0.5]
    for robot, q0 in zip(robots, q0s, strict=True):
        assert robot.state_lists()[0] == pytest.approx(q0)
        alone = World(PLANAR)  # the same arm alone: the inverse dynamics to expect
        ref = Robot(alone, "a465_planar", q0=q0).inverse_dynamics(q0, dq, ddq)
        np.testing.assert_array_equal(robot.inverse_dynamics(q0, dq, ddq), ref)
        alone.close()
    for w in worlds:
        w.close()


def test_invalid_physics_settings_raise():
    with pytest.raises(ValueError):
        PhysicsSettings(dt=0.0).validate()
    with pytest.raises(ValueError):
        PhysicsSettings(steps_per_control=0).validate()
    with pytest.raises(ValueError):
        ContactParameters(stiffness=1e5)
