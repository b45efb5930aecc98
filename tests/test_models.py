"""Oracle tests: each closed-form model against PyBullet for the shipped URDF, and the thesis's
printed values (thesis App. B, docs/papers.md T1-T3)."""

import numpy as np
import pytest

from contactgym.models import arms
from contactgym.models import chain as chain_mod
from contactgym.models.arms import ROBOTS, PlanarA465Model, motor_terms
from contactgym.models.small import dot3, solve3
from contactgym.models.urdf import assets_dir, chain_to_urdf
from contactgym.sim import PhysicsSettings, Robot, World


def _random_state(model, rng):
    if model.spec.name in ("drillbot", "slider"):
        return rng.uniform(-0.3, 0.3, model.n), rng.uniform(-2, 2, model.n)
    return rng.uniform(-np.pi, np.pi, model.n), rng.uniform(-2, 2, model.n)


def _rel(a, b):
    return np.linalg.norm(a - b) / max(np.linalg.norm(b), 1.0)


@pytest.mark.parametrize("name", sorted(ROBOTS))
def test_model_matches_pybullet(name, rng):
    """H, g, C(q, dq) dq, the task Jacobian and FK agree with PyBullet at 50 random states."""
    spec_fn, model_fn = ROBOTS[name]
    model = model_fn()
    world = World(PhysicsSettings(gravity=spec_fn().gravity))
    robot = Robot(world, name)
    try:
        assert robot.n == model.n
        np.testing.assert_allclose(robot.damping, np.diag(model.D))
        for _ in range(50):
            q, dq = _random_state(model, rng)
            assert _rel(model.mass_matrix(q), robot.mass_matrix(q)) < 1e-8
            assert _rel(model.gravity(q), robot.gravity(q)) < 1e-8
            assert _rel(model.coriolis_matrix(q, dq) @ dq, robot.coriolis(q, dq)) < 1e-8
            Jg = robot.jacobian(q)
            J_pb = np.vstack([Jg[:2], Jg[5:6]]) if model.task == "planar" else Jg[:3]
            J = model.jacobian(q)
            assert _rel(J, J_pb[: J.shape[0]] if J.shape[0] > 1 else Jg[:1]) < 1e-8
            robot.reset_state(q)
            assert np.linalg.norm(robot.link_pose()[0] - model.tip_position(q)) < 1e-6
            # inverse dynamics, including the URDF joint damping PyBullet leaves out
            ddq = rng.uniform(-3, 3, model.n)
            assert (
                _rel(model.inverse_dynamics(q, dq, ddq), robot.inverse_dynamics(q, dq, ddq)) < 1e-8
            )
    finally:
        world.close()


def test_set_joint_damping_is_what_the_arm_feels_and_what_inverse_dynamics_adds():
    """Raising the joints' damping by d_x (as the motor dynamics do) gives the step a torque
    of -d_x dq would (bitwise), and Robot.damping, which inverse_dynamics adds, follows."""
    spec_fn, _ = ROBOTS["a465_planar"]
    q0, dq0 = np.array([0.3, -0.5, 0.4]), np.array([0.5, -0.4, 0.8])
    extra = np.array([30.0, 20.0, 10.0])
    after = {}
    for mode in ("damping", "torque"):
        world = World(PhysicsSettings(gravity=spec_fn().gravity))
        try:
            robot = Robot(world, "a465_planar", q0=q0)
            robot.reset_state(q0, dq0)
            D = robot.damping.copy()
            if mode == "damping":
                robot.set_joint_damping(D + extra)
                assert robot.damping.tolist() == (D + extra).tolist()
                tau = robot.inverse_dynamics(q0, dq0, np.zeros(3))
                robot.set_joint_damping(D)
                assert tau - robot.inverse_dynamics(q0, dq0, np.zeros(3)) == pytest.approx(
                    extra * dq0, rel=1e-12
                )
                robot.set_joint_damping(D + extra)
                robot.set_torques(np.zeros(3))
            else:
                robot.set_torques(-extra * dq0)
            world.step()
            after[mode] = robot.state_lists()[1]
            with pytest.raises(ValueError, match="damping"):
                robot.set_joint_damping([1.0, -1.0, 0.0])
        finally:
            world.close()
    assert after["damping"] == after["torque"]


def _twisted_chain():
    """A made-up chain with rotated joint origins, an oblique axis and a prismatic joint (the
    shipped robots have none of these)."""
    L = chain_mod.LinkSpec
    links = (
        L(
            "a",
            "revolute",
            (0.1, 0.0, 0.2),
            (0.3, -0.2, 0.5),
            (0, 0, 1),
            2.0,
            (0.1, 0, 0),
            (1, 2, 3),
        ),
        L("b", "prismatic", (0.0, 0.3, 0.0), (0.0, 0.4, 0.0), (0.6, 0.0, 0.8), 1.5, (0, 0.1, 0)),
        L("c", "revolute", (0.2, 0.0, 0.0), (1.0, 0.0, -0.7), (0, 1, 0), 1.0, (0.05, 0, 0.02)),
        L("tip", "fixed", (0.1, 0.0, 0.0), (0.2, 0.1, 0.0)),
    )
    return chain_mod.ChainModel(chain_mod.ChainSpec("twisted", links, gravity=(0.0, 0.0, -9.81)))


@pytest.mark.parametrize("name", [*sorted(ROBOTS), "twisted"])
def test_rnea_matches_the_composite_form(name, rng):
    """Newton-Euler (the shipped recursion) against the independent Lagrangian form
    H(q) ddq + C(q, dq) dq + g(q) (composite inertia, Christoffel symbols by complex step), also
    with rotated origins and prismatic joints."""
    chain = _twisted_chain() if name == "twisted" else ROBOTS[name][1]().chain
    for _ in range(20):
        q, dq, ddq = rng.uniform(-3, 3, (3, chain.n))
        tau = chain.rnea(q, dq, ddq)
        lagrange = chain.mass_matrix(q) @ ddq + chain.coriolis_matrix(q, dq) @ dq + chain.gravity(q)
        assert tau.dtype == np.float64
        np.testing.assert_allclose(tau, lagrange, rtol=1e-10, atol=1e-10)


def test_planar_closed_form_matches_table_model(rng):
    closed = PlanarA465Model()
    table = arms.ArmModel(arms.planar_a465_spec(), task="planar")
    for _ in range(50):
        q, dq = rng.uniform(-np.pi, np.pi, 3), rng.uniform(-2, 2, 3)
        np.testing.assert_allclose(closed.mass_matrix(q), table.mass_matrix(q), atol=1e-12)
        np.testing.assert_allclose(
            closed.coriolis_matrix(q, dq), table.coriolis_matrix(q, dq), atol=1e-12
        )
        np.testing.assert_allclose(closed.gravity(q), table.gravity(q), atol=1e-12)
        np.testing.assert_allclose(closed.jacobian(q), table.jacobian(q), atol=1e-12)
        np.testing.assert_allclose(closed.fk(q), table.fk(q), atol=1e-12)
        u, ddq = rng.normal(size=3), rng.normal(size=3)
        np.testing.assert_allclose(closed.jacobian_dot(q, u), table.jacobian_dot(q, u), atol=1e-12)
        np.testing.assert_allclose(
            closed.inverse_dynamics(q, dq, ddq), table.inverse_dynamics(q, dq, ddq), atol=1e-10
        )


def test_thesis_oracles():
    """Thesis App. B values with the corrected parameters (docs/papers.md T1-T3, T7, TN1)."""
    m = PlanarA465Model()
    np.testing.assert_allclose(
        m.mass_matrix(np.zeros(3)),
        [[6.51804, 2.28728, 0.23250], [2.28728, 1.38176, 0.20940], [0.23250, 0.20940, 0.18490]],
        atol=1e-5,
    )
    q = np.deg2rad([30, -60, 45])
    np.testing.assert_allclose(
        m.mass_matrix(q),
        [[5.61969, 1.83093, 0.22454], [1.83093, 1.36741, 0.20222], [0.22454, 0.20222, 0.18490]],
        atol=1e-5,
    )
    np.testing.assert_allclose(m.gravity(q), [106.62179, 23.38083, 0.66330], atol=1e-5)
    q0 = m.ik([0.482, 0.154, np.deg2rad(-30)])
    np.testing.assert_allclose(np.rad2deg(q0), [73.229, -94.499, -8.731], atol=1e-3)
    assert np.linalg.det(m.jacobian(q0)) == pytest.approx(-0.11514, abs=1e-5)
    assert m.p[1] == pytest.approx(1.33276, abs=1e-5)  # corrected p2
    assert m.p[4] == pytest.approx(0.02310, abs=1e-5)  # corrected p5
    inertia, damping, volts = motor_terms()
    np.testing.assert_allclose(inertia, [0.903, 0.903, 0.049], atol=1e-6)
    np.testing.assert_allclose(damping, [321.018, 321.018, 233.404], atol=1e-3)
    mm = PlanarA465Model(motors=True)
    np.testing.assert_allclose(mm.p[[0, 1, 2]], [5.561, 2.23576, 0.2339], atol=1e-4)
    np.testing.assert_allclose(mm.p[[8, 9, 10]], [323.618, 323.518, 234.904], atol=1e-3)
    eig = np.linalg.eigvalsh(m.mass_matrix(np.deg2rad([0, 90, 0])))
    assert 0.1389 - 1e-3 <= eig.min() and eig.max() <= 7.4007 + 1e-3


@pytest.mark.parametrize("name", sorted(ROBOTS))
def test_skew_symmetry_and_ik(name, rng):
    """Property 2.2: dH/dt - 2C is skew-symmetric; closed-form IK inverts FK."""
    model = ROBOTS[name][1]()
    for _ in range(10):
        q, dq = _random_state(model, rng)
        dH = np.einsum("kij,k->ij", model.chain.mass_matrix_derivatives(q), dq)
        N = dH - 2 * model.coriolis_matrix(q, dq)
        np.testing.assert_allclose(N + N.T, 0.0, atol=1e-9)
    for _ in range(10):
        q = _random_state(model, rng)[0]
        if model.spec.name in ("drillbot", "slider"):
            np.testing.assert_allclose(model.ik(model.fk(q)), q, atol=1e-12)
            continue
        x = model.fk(q)
        q_back = model.ik(x)
        np.testing.assert_allclose(model.fk(q_back), x, atol=1e-9)


def test_jacobian_dot_matches_finite_difference(rng):
    model = ROBOTS["a465_spatial"][1]()
    q, u = rng.normal(size=3), rng.normal(size=3)
    h = 1e-6
    fd = (model.jacobian(q + h * u) - model.jacobian(q - h * u)) / (2 * h)
    np.testing.assert_allclose(model.jacobian_dot(q, u), fd, atol=1e-7)


@pytest.mark.parametrize("name", ["a465_spatial", "a255_spatial_pad", "haptic_master"])
def test_anthropomorphic_closed_forms_match_the_table_model_on_a_moved_base(name, rng):
    """fk, J, dJ/dt (closed form) and IK of the spatial arms against the table model (complex
    step for dJ/dt), with the base moved and turned."""
    spec = ROBOTS[name][0]()
    model = arms.AnthropomorphicModel(spec, base_xyz=(0.4, -0.2, 0.1), base_yaw=2.0)
    table = arms.ArmModel(spec, base_xyz=(0.4, -0.2, 0.1), base_yaw=2.0)
    for _ in range(20):
        q, u = rng.uniform(-2, 2, 3), rng.normal(size=3)
        np.testing.assert_allclose(model.fk(q), table.fk(q), atol=1e-12)
        np.testing.assert_allclose(model.jacobian(q), table.jacobian(q), atol=1e-12)
        np.testing.assert_allclose(model.jacobian_dot(q, u), table.jacobian_dot(q, u), atol=1e-12)
        np.testing.assert_allclose(model.fk(model.ik(model.fk(q))), model.fk(q), atol=1e-9)


@pytest.mark.parametrize(
    "spec, base, yaw",
    [
        (arms.spatial_a465_spec, (0.0, 0.0, 0.0), 0.0),
        (arms.haptic_master_spec, (0.1, 0.6, 0.2), 0.7),
    ],
)
def test_anthropomorphic_ik_velocity_and_the_3x3_solves(spec, base, yaw, rng):
    """The fused IK + J^-1 dx on floats and solve3 against np.linalg.solve; out of reach
    and singular inputs raise."""
    model = arms.AnthropomorphicModel(spec(), base_xyz=base, base_yaw=yaw)
    for _ in range(200):
        q = rng.uniform(-2.0, 2.0, 3)
        q[2] = -abs(q[2]) - 0.2  # elbow up, away from the stretched-arm singularity
        dx = rng.normal(size=3)
        x = model.fk(q)
        q_ik, dq = model.ik_velocity(x, dx)
        np.testing.assert_allclose(model.fk(q_ik), x, atol=1e-12)
        np.testing.assert_array_equal(q_ik, model.ik(x))
        J = model.jacobian(q_ik)
        np.testing.assert_allclose(dq, np.linalg.solve(J, dx), rtol=1e-10, atol=1e-12)
        np.testing.assert_allclose(solve3(J, dx), np.linalg.solve(J, dx), rtol=1e-10, atol=1e-12)
        np.testing.assert_array_equal(solve3(J.tolist(), dx.tolist()), solve3(J, dx))
    with pytest.raises(ValueError, match="out of reach"):
        model.ik(np.array([5.0, 0.0, 0.0]))
    for solve in (
        lambda: solve3(np.ones((3, 3)), np.ones(3)),
        lambda: solve3([[1.0] * 3] * 3, [1.0] * 3),
    ):
        with pytest.raises(np.linalg.LinAlgError):
            solve()


def test_anthropomorphic_api_takes_sequences_and_returns_arrays(rng):
    """fk, jacobian, fk_jacobian, ik, ik_velocity and jacobian_dot: arrays, lists and tuples in
    give the same float64 arrays out; fk_jacobian is (fk, jacobian) from one evaluation."""
    model = arms.AnthropomorphicModel(arms.spatial_a465_spec(), base_xyz=(0.1, 0.2, 0.0))
    for _ in range(20):
        q, u = rng.uniform(-2, 2, 3), rng.normal(size=3)
        q[2] = -abs(q[2]) - 0.2
        x, dx = model.fk(q), rng.normal(size=3)
        for conv in (np.asarray, list, tuple):
            x_, J_ = model.fk_jacobian(conv(q))
            np.testing.assert_array_equal(x_, model.fk(q))
            np.testing.assert_array_equal(J_, model.jacobian(conv(q)))
            np.testing.assert_array_equal(
                model.jacobian_dot(conv(q), conv(u)), model.jacobian_dot(q, u)
            )
            q_ik, dq = model.ik_velocity(conv(x), conv(dx))
            np.testing.assert_array_equal(q_ik, model.ik(x))
            np.testing.assert_array_equal(dq, solve3(model.jacobian(q_ik), dx))
            for out in (x_, J_, q_ik, dq, model.ik(conv(x))):
                assert type(out) is np.ndarray and out.dtype == np.float64


def test_shipped_urdfs_are_generated_from_the_tables():
    for name, (spec_fn, _) in ROBOTS.items():
        shipped = (assets_dir() / f"{name}.urdf").read_text()
        assert shipped == chain_to_urdf(spec_fn()), (
            f"assets/{name}.urdf is stale: run python -m contactgym.models.urdf"
        )


def test_dot3_is_numpy_dot_bitwise():
    """The float laws' dot products (the cooperative law's j m, j dm, j' m) give the very value
    numpy's dot of (3,) arrays gives, on random vectors over many magnitudes."""
    rng = np.random.default_rng(0)
    for _ in range(2000):
        a, b = rng.normal(size=3) * 10.0 ** rng.integers(-6, 6, 3), rng.normal(size=3)
        assert dot3(a.tolist(), b.tolist()) == float(a.dot(b))
