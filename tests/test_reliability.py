"""Reliability of every registered env: bad input, leaks, determinism, instability, long runs."""

import os
import subprocess
import sys
from functools import partial

import gymnasium as gym
import numpy as np
import pybullet
import pytest

import contactgym
from contactgym.models import PlanarA465Model, Plane
from contactgym.sim import ContactSensor, PhysicsSettings, Robot, World, build_surface

ENV_IDS = contactgym.env_ids()


def _rollout(env_id, seed, steps=200):
    env = gym.make(env_id)
    obs, _ = env.reset(seed=seed)
    rng = np.random.default_rng(seed)
    out = []
    for _ in range(steps):
        a = rng.uniform(-0.2, 0.2, env.action_space.shape).astype(np.float32)
        obs, r, term, trunc, _ = env.step(a)
        out.append(np.concatenate([np.ravel(v) for v in obs.values()] + [[r]]))
        if term or trunc:
            obs, _ = env.reset(seed=seed + 1)
    env.close()
    return np.array(out)


@pytest.mark.parametrize("env_id", ENV_IDS)
def test_bad_input_raises_and_env_survives(env_id):
    env = gym.make(env_id)
    env.reset(seed=0)
    shape = env.action_space.shape
    for bad in (
        np.full(shape, np.nan),
        np.full(shape, np.inf),
        np.zeros((shape[0] + 1,)),
        np.zeros(shape + (1,)),
        "torque",
    ):
        with pytest.raises(ValueError):
            env.step(bad)
    with pytest.raises(ValueError):
        env.reset(options={"no_such_option": 1})
    with pytest.raises(ValueError):
        env.reset(options="plane80")
    env.reset(seed=0)
    obs, *_ = env.step(np.zeros(shape, dtype=np.float32))
    assert all(np.all(np.isfinite(v)) for v in obs.values())
    env.close()
    with pytest.raises(ValueError):
        gym.make(env_id, physics={"dt": -1.0})
    with pytest.raises(ValueError), pytest.warns(UserWarning, match="render_mode='window'"):
        gym.make(env_id, render_mode="window")  # gymnasium warns, the env refuses


@pytest.mark.parametrize("env_id", ENV_IDS)
def test_out_of_space_actions_are_clipped(env_id):
    a, b = gym.make(env_id), gym.make(env_id)
    a.reset(seed=0)
    b.reset(seed=0)
    big = np.full(a.action_space.shape, 7.0, dtype=np.float32)
    oa = a.step(big)[0]
    ob = b.step(np.ones(a.action_space.shape, dtype=np.float32))[0]
    for k in oa:
        assert np.array_equal(oa[k], ob[k])
    a.close()
    b.close()


@pytest.mark.parametrize("env_id", ENV_IDS)
def test_seeded_rollouts_are_bitwise_identical_in_and_across_processes(env_id):
    a, b = _rollout(env_id, 3), _rollout(env_id, 3)
    assert np.array_equal(a, b)
    code = (
        f"import numpy as np, sys; sys.path.insert(0, {os.getcwd()!r}); "
        f"from tests.test_reliability import _rollout; "
        f"sys.stdout.write(_rollout({env_id!r}, 3).tobytes().hex())"
    )
    out = subprocess.run(
        [sys.executable, "-c", code], capture_output=True, text=True, check=True, timeout=300
    )
    assert bytes.fromhex(out.stdout.strip().splitlines()[-1]) == a.tobytes()


@pytest.mark.parametrize("env_id", ENV_IDS)
def test_async_vector_env_with_spawn_matches_serial(env_id):
    # "module:id" makes each spawned worker import contactgym (which registers the ids)
    vec = gym.vector.AsyncVectorEnv(
        [partial(gym.make, f"contactgym:{env_id}")] * 2, context="spawn"
    )
    obs, _ = vec.reset(seed=[5, 6])
    serial = [gym.make(env_id) for _ in range(2)]
    sobs = [e.reset(seed=s)[0] for e, s in zip(serial, (5, 6), strict=True)]
    a = np.zeros((2,) + vec.single_action_space.shape, dtype=np.float32)
    for _ in range(20):
        obs, *_ = vec.step(a)
        sobs = [e.step(a[0])[0] for e in serial]
    for i in range(2):
        for k in obs:
            assert np.array_equal(obs[k][i], sobs[i][k])
    vec.close()
    for e in serial:
        e.close()


@pytest.mark.parametrize("env_id", ENV_IDS)
def test_bang_bang_never_leaks_non_finite(env_id):
    env = gym.make(env_id)
    env.reset(seed=0)
    rng = np.random.default_rng(0)
    for _ in range(2000):
        a = rng.choice([-1.0, 1.0], env.action_space.shape).astype(np.float32)
        obs, r, term, trunc, info = env.step(a)
        assert all(np.all(np.isfinite(v)) for v in obs.values()) and np.isfinite(r)
        if term or trunc:
            env.reset()
    env.close()


@pytest.mark.parametrize("env_id", ENV_IDS)
def test_physics_blow_up_ends_with_unstable_flag(env_id):
    env = gym.make(env_id)
    env.reset(seed=0)
    client = env.unwrapped.world.client
    for body in range(client.getNumBodies()):
        for j in range(client.getNumJoints(body)):
            if client.getJointInfo(body, j)[2] != pybullet.JOINT_FIXED:
                # a blown-up integrator: the joint velocities become NaN
                client.resetJointState(body, j, 0.3, float("nan"))
    for _ in range(50):
        obs, r, term, trunc, info = env.step(np.zeros(env.action_space.shape, np.float32))
        assert all(np.all(np.isfinite(v)) for v in obs.values())
        if term or trunc:
            break
    assert term and info["unstable"] and info["episode_metrics"]["unstable"]
    env.close()


@pytest.mark.slow
@pytest.mark.parametrize("env_id", ENV_IDS)
def test_make_step_close_cycles_leak_nothing(env_id):
    def rss_mb():
        with open("/proc/self/statm") as f:
            return int(f.read().split()[1]) * os.sysconf("SC_PAGE_SIZE") / 2**20

    clients = set()
    for i in range(300):
        env = gym.make(env_id)
        env.reset(seed=i)
        env.step(np.zeros(env.action_space.shape, np.float32))
        clients.add(env.unwrapped.world.client._client)
        env.close()
        if i == 20:
            base = rss_mb()
    assert not any(pybullet.isConnected(c) for c in clients)
    assert rss_mb() - base < 50.0


@pytest.mark.slow
@pytest.mark.parametrize("env_id", [e for e in ENV_IDS if "CooperativeGrasp" not in e])
def test_10000_steps_with_the_baseline_stay_bounded(env_id):
    env = gym.make(env_id)
    obs, _ = env.reset(seed=0)
    policy = contactgym.make_baseline(env, contactgym.list_baselines(env_id)[0])
    policy.reset(seed=0)
    for _ in range(10_000):
        obs, r, term, trunc, info = env.step(policy(obs))
        assert all(np.all(np.isfinite(v)) and np.all(np.abs(v) < 1e6) for v in obs.values())
        assert not info["unstable"]
        if term or trunc:
            obs, _ = env.reset()
            policy.reset()
    env.close()


def test_force_reading_at_rest_does_not_drift():
    """A static push held for 10,000 steps reads the same force throughout (bound 1e-6 N)."""
    model = PlanarA465Model()
    world = World(PhysicsSettings(dt=1e-3, gravity=(0.0, -9.81, 0.0)))
    plane = Plane.from_angle((0.482, 0.154), 60.0)
    x0 = np.array([0.482, 0.154, np.deg2rad(-30)])
    robot = Robot(world, "a465_planar", q0=model.ik(x0))
    sensor = ContactSensor(world, robot.body, robot.tip_link, build_surface(world, plane, 0.01))
    n = plane.normal
    Pt = np.eye(2) - np.outer(n, n)
    forces = []
    for k in range(10_000):
        q, dq = robot.state()
        x, J = model.fk(q), model.jacobian(q)
        v = J @ dq
        F = np.r_[
            -20.0 * n + Pt @ (2000 * (x0[:2] - x[:2]) - 100 * v[:2]), 50 * (x0[2] - x[2]) - 5 * v[2]
        ]
        robot.set_torques(model.gravity(q) + J.T @ F)
        world.step()
        if k >= 1000:
            forces.append(sensor.read().normal_force)
    world.close()
    assert np.ptp(forces) < 1e-6 and abs(np.mean(forces) - 20.0) < 1e-3


@pytest.mark.slow
def test_full_80s_cooperative_schedule_completes_bounded():
    """The long run: the whole 80 s schedule with the observer baseline."""
    env = gym.make("contactgym/CooperativeGrasp-v0")
    obs, _ = env.reset(seed=0)
    policy = contactgym.make_baseline(env, "observer")
    policy.reset(seed=0)
    steps = 0
    while True:
        obs, r, term, trunc, info = env.step(policy(obs))
        steps += 1
        assert all(np.all(np.isfinite(v)) and np.all(np.abs(v) < 1e6) for v in obs.values())
        if term or trunc:
            break
    env.close()
    assert trunc and not term and not info["unstable"] and not info.get("dropped", False)
    assert info["time"] == pytest.approx(80.0, abs=0.01) and steps > 8000


@pytest.mark.parametrize(
    "env_id, low, high",
    [
        ("contactgym/SurfaceTracking-v0", 1e3, 5e3),  # the A465/A255 torque limits: kN, where
        ("contactgym/Teleoperation-v0", 1e3, 5e3),  # the tasks press 10-50 N
        ("contactgym/CooperativeGrasp-v0", 1e3, 5e3),
        ("contactgym/ArmImpact-v0", 2e4, 4e4),  # torque_scale 10: the paper's ideal actuators
        ("contactgym/Impact-v0", 1.9e6, 2.1e6),  # the slider's 1 MN ideal actuator
    ],
)
def test_an_implausible_contact_force_is_a_blow_up(env_id, low, high):
    """A contact force above the env's bound (twice what its actuators can hold at the start
    pose, plus the wall's impact force in Impact) ends the episode as unstable, and the metrics
    say why; the bound is far above what the baselines press with."""
    env = gym.make(env_id)
    env.reset(seed=0)
    base = env.unwrapped
    bound = base.max_contact_force
    assert low < bound < high
    reading = base._contact_info
    base._contact_info = lambda: (True, 2.0 * bound, 0.0)  # the sensor reports a blow-up's force
    _, reward, terminated, _, info = env.step(np.zeros(env.action_space.shape, np.float32))
    assert terminated and info["unstable"] and reward == -100.0
    assert info["episode_metrics"]["implausible_force"] is True
    base._contact_info = reading
    env.reset(seed=0)
    _, _, terminated, _, info = env.step(np.zeros(env.action_space.shape, np.float32))
    assert not info["unstable"]
    env.close()


@pytest.mark.parametrize("rated", [False, True])
def test_a_noisy_force_sensor_blow_up_is_flagged_not_reported(rated):
    """pid_local on plane60 with 1 N of force noise. Given as a reset option, the noise is one
    its context does not know: the law runs its ideal tuning, presses kilonewtons within a few
    hundred steps, and the episode ends there, flagged as an implausible force. Given as the
    env's argument, it is the sensor's rated noise, the law filters for it and the whole
    episode runs in contact, far below the bound."""
    kwargs = {"force_noise": 1.0} if rated else {}
    env = gym.make("contactgym/SurfaceTracking-v0", **kwargs)
    options = {"scenario": "plane60"} | ({} if rated else {"force_noise": 1.0})
    policy = contactgym.make_baseline(env, "pid_local")
    obs, _ = env.reset(seed=0, options=options)
    policy.reset(seed=0)
    bound, peak, steps = env.unwrapped.max_contact_force, 0.0, 0
    terminated = truncated = False
    while not (terminated or truncated):
        obs, _, terminated, truncated, info = env.step(policy(obs))
        peak, steps = max(peak, info["contact_force"]), steps + 1
    metrics = info["episode_metrics"]
    if rated:
        assert truncated and not info["unstable"] and metrics["contact_losses"] == 0
        assert peak < 0.05 * bound
    else:  # a force above the bound is never reported as a result: it ends the episode
        assert terminated and info["unstable"] and metrics["implausible_force"] is True
        assert peak > bound and steps < 1000
    env.close()
