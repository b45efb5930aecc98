"""CooperativeGrasp-v0 (paper 000): env contract, physics oracles, the controller identities of
docs/papers.md AN1-AN2 and short closed-loop runs of the controller-observer."""

from __future__ import annotations

import copy
import dataclasses
import inspect
from types import SimpleNamespace

import gymnasium as gym
import numpy as np
import pytest
from gymnasium.utils.env_checker import check_env

import contactgym
from contactgym.controllers.cooperative_observer import (
    PAPER_GAINS,
    CooperativeArmLaw,
    CooperativeObserverPolicy,
    SensorTare,
    force_cutoff_hz,
)
from contactgym.envs.conditions import Range
from contactgym.envs.cooperative_grasp import (
    B1,
    B2,
    CONDITIONS,
    ArmContext,
    CooperativeGraspContext,
    CooperativeGraspEnv,
    GraspSchedule,
    evaluation_cases,
    robustness_cases,
)
from contactgym.models.arms import (
    AnthropomorphicModel,
    ArmModel,
    spatial_a255_spec,
    spatial_a465_spec,
)
from contactgym.models.filters import LowPass
from contactgym.models.projections import projections, projections_dot

ENV_ID = "contactgym/CooperativeGrasp-v0"


def _models():
    return [
        AnthropomorphicModel(spatial_a465_spec("pad")),
        AnthropomorphicModel(spatial_a255_spec("pad"), base_xyz=(1.25, 0, 0), base_yaw=np.pi),
    ]


def _run(env, baseline, seed, steps=None):
    """(last observation, last info, steps taken, the step's (terminated, truncated))."""
    obs, _ = env.reset(seed=seed)
    policy = contactgym.make_baseline(env, baseline)
    policy.reset(seed=seed)
    k, info, done = 0, {}, (False, False)
    while steps is None or k < steps:
        obs, _, term, trunc, info = env.step(policy(obs))
        k += 1
        done = (term, trunc)
        if term or trunc:
            break
    return obs, info, k, done


# ----------------------------------------------------------------------------- env contract
def test_check_env_and_make():
    env = CooperativeGraspEnv(schedule="circle", time_scale=0.1)
    check_env(env, skip_render_check=True)
    env.close()
    made = gym.make(ENV_ID, schedule="circle", time_scale=0.1)
    check_env(made.unwrapped, skip_render_check=True)
    assert set(contactgym.list_baselines(ENV_ID)) == {"observer", "numdiff"}
    made.close()


def test_velocities_absent_by_default():
    env = gym.make(ENV_ID, schedule="circle")
    obs, _ = env.reset(seed=0)
    assert "dq" not in obs and "dq" not in env.observation_space.spaces
    env.close()
    env = gym.make(ENV_ID, schedule="circle", velocity_observed=True)
    obs, _ = env.reset(seed=0)
    assert obs["dq"].shape == (6,)
    env.close()


def test_bad_arguments_and_options_raise():
    with pytest.raises(ValueError, match="schedule"):
        CooperativeGraspEnv(schedule="square")
    with pytest.raises(ValueError, match=r"argument 'time_scale' must be a number in \(0, 10\]"):
        CooperativeGraspEnv(time_scale=0.0)
    with pytest.raises(ValueError, match="force_noise"):
        CooperativeGraspEnv(force_noise=-1.0)
    with pytest.raises(ValueError, match="argument 'velocity_observed' must be a bool"):
        CooperativeGraspEnv(velocity_observed="yes")
    with pytest.raises(ValueError, match="position_weight"):
        CooperativeGraspEnv(position_weight=-1.0)
    with pytest.raises(ValueError, match=r"unknown arguments \['duration'\]"):
        CooperativeGraspEnv(duration=10.0)  # the schedule sets the duration
    env = CooperativeGraspEnv(schedule="circle")
    with pytest.raises(ValueError, match="unknown reset options"):
        env.reset(seed=0, options={"mass": 1.0})
    with pytest.raises(ValueError, match=r"reset option 'box_mass' must be a number in \(0, 5\]"):
        env.reset(seed=0, options={"box_mass": -0.1})
    with pytest.raises(ValueError, match="reset option 'friction'"):
        env.reset(seed=0, options={"friction": "high"})
    with pytest.raises(ValueError, match="reset option 'start_noise'"):
        env.reset(seed=0, options={"start_noise": 0.1})
    env.reset(seed=0)
    with pytest.raises(ValueError):
        env.step(np.full(6, np.nan))
    with pytest.raises(ValueError):
        contactgym.make_baseline(env, "observer", k_d=-1.0)
    env.close()


def test_arguments_and_options_are_declared():
    names = [p.name for p in CooperativeGraspEnv._all_params]  # the conditions' included
    assert list(inspect.signature(CooperativeGraspEnv).parameters)[2:] == names
    env = CooperativeGraspEnv(schedule="circle", box_mass=0.5, friction=1.2)
    assert env.params.box_mass == 0.5 and env.schedule_kind == "circle"
    env.reset(seed=0)  # absent options: the constructor's values
    assert (env.box_mass, env.friction) == (0.5, 1.2)
    env.reset(seed=0, options={"box_mass": 1.0, "friction": 0.6})
    assert (env.box_mass, env.friction) == (1.0, 0.6)
    env.close()


def test_observation_fields_are_documented():
    doc = CooperativeGraspEnv.__doc__
    fields = (*CooperativeGraspEnv.observation_fields, CooperativeGraspEnv.velocity_field)
    for f in fields:
        assert f"``{f.key}``" in doc, f.key
    env = CooperativeGraspEnv(schedule="circle", velocity_observed=True)
    assert set(env.observation_space.spaces) == {f.key for f in fields}
    obs, _ = env.reset(seed=0)
    np.testing.assert_array_equal(obs["dq"], env._dq_true)
    env.close()


def test_controller_context_is_typed():
    env = CooperativeGraspEnv(schedule="circle", shared_sensor=True)
    env.reset(seed=0)
    ctx = env.controller_context()
    assert isinstance(ctx, CooperativeGraspContext) and ctx.shared_sensor
    assert ctx.dt == pytest.approx(0.009)
    np.testing.assert_array_equal(ctx.torque_limit, env.limits)
    assert all(isinstance(a, ArmContext) for a in ctx.arms) and len(ctx.arms) == 2
    assert [a.sign for a in ctx.arms] == [-1.0, 1.0] and [a.plane for a in ctx.arms] == [B1, B2]
    np.testing.assert_array_equal(np.concatenate([a.q0 for a in ctx.arms]), env.q0)
    with pytest.raises(dataclasses.FrozenInstanceError):
        ctx.shared_sensor = False
    env.close()


def test_reward_terms_are_the_documented_weighted_errors():
    """Free motion (full schedule, start): the position term only; constrained (circle): position
    and force; each weight scales its term and the reward is their sum."""
    for schedule, keys in (("full", {"position"}), ("circle", {"position", "force"})):
        env = CooperativeGraspEnv(schedule=schedule, position_weight=50.0, force_weight=1.0)
        env.reset(seed=0)
        _, reward, _, _, info = env.step(np.zeros(6))
        terms = info["reward_terms"]
        assert set(terms) == keys and reward == pytest.approx(sum(terms.values()), abs=0.0)
        log = env.episode_log
        e = log["x"][-1] - log["x_ref"][-1]
        pos = np.linalg.norm(e[:3]) + np.linalg.norm(e[3:])
        assert terms["position"] == pytest.approx(-50.0 * pos, rel=1e-12)
        if "force" in keys:
            df = np.abs(log["force_true"][-1] - log["force_ref"][-1]).sum()
            assert terms["force"] == pytest.approx(-df, rel=1e-12)
        env.close()


def test_schedule_matches_the_paper():
    sch = GraspSchedule("full")
    x, dx, _, f, con = sch(40.0)  # half-way round the circle: the bottom, theta = pi
    np.testing.assert_allclose(x[1:3], [0.0, 0.485], atol=1e-12)
    np.testing.assert_allclose([x[0], x[3]], [B1, B2])
    assert con and f[0] == pytest.approx(15 + 5 * np.sin(6 * np.pi * 20 / 80))
    assert np.max(np.abs(dx)) == pytest.approx(0.05 * 2 * np.pi * 1.875 / 40, rel=1e-9)
    for t, fd in ((5.0, 0.0), (12.0, 3.0), (65.0, 7.5), (75.0, 0.0)):
        assert sch(t)[3][0] == pytest.approx(fd)
    assert not sch(9.99)[4] and sch(10.0)[4] and not sch(70.0)[4]
    fast = GraspSchedule("full", scale=0.5)
    np.testing.assert_allclose(fast(20.0)[0], sch(40.0)[0])
    np.testing.assert_allclose(fast(20.0)[1], 2 * sch(40.0)[1])


# ----------------------------------------------------------------------------- model oracles
@pytest.mark.parametrize("i", [0, 1])
def test_closed_form_arm_matches_the_chain_model_and_pybullet(i):
    model = _models()[i]
    chain_model = ArmModel(model.spec, base_xyz=model.base_xyz, base_yaw=model.base_yaw)
    env = CooperativeGraspEnv(schedule="circle")
    env.reset(seed=0)
    robot = env.unwrapped.robots[i]
    rng = np.random.default_rng(i)
    for _ in range(3):
        q, dq, ddq = rng.normal(size=(3, 3))
        np.testing.assert_allclose(model.fk(q), chain_model.tip_position(q), atol=1e-12)
        np.testing.assert_allclose(model.jacobian(q), chain_model.jacobian(q), atol=1e-12)
        np.testing.assert_allclose(
            model.jacobian_dot(q, dq), chain_model.jacobian_dot(q, dq), atol=1e-10
        )
        tau = model.inverse_dynamics(q, dq, ddq)
        H, C = model.mass_matrix(q), model.coriolis_matrix(q, dq)
        np.testing.assert_allclose(
            tau, H @ ddq + C @ dq + model.D @ dq + model.gravity(q), atol=1e-9
        )
        np.testing.assert_allclose(tau, robot.inverse_dynamics(q, dq, ddq), atol=1e-6)
        np.testing.assert_allclose(robot.mass_matrix(q), model.mass_matrix(q), atol=1e-6)
    env.close()


def test_sampled_data_conditions_hold_for_the_placeholder_arms():
    """docs/papers.md AN4 on the path: 0 < m_eff (xi_bar B + xi) < 2, K_R T_s/lambda_min(H) <~ 1."""
    env = CooperativeGraspEnv()
    env.reset(seed=0)
    sch = env.schedule
    for i, (model, K_R) in enumerate(zip(_models(), (60.0, 15.0), strict=True)):
        for t in np.linspace(10.0, 70.0, 13):
            x = sch(t)[0][3 * i : 3 * i + 3] - env.offsets[i]
            q = model.ik(x)
            H = model.mass_matrix(q)
            Jx = model.jacobian(q)[0]
            m_eff = 1.0 / (Jx @ np.linalg.solve(H, Jx))
            assert 0 < m_eff * (1e-4 * 100 + 1e-3) < 2
            assert K_R * 0.009 / np.linalg.eigvalsh(H)[0] < 1.0
    env.close()


# ------------------------------------------------------- docs/papers.md AN1-AN2 identities
@pytest.mark.parametrize("i", [0, 1])
def test_projection_identities_and_analytic_derivatives(i):
    model = arm = _models()[i]
    sign = (-1.0, 1.0)[i]
    q = model.ik(np.array([(B1 - 0.02, B2 + 0.02)[i], 0.03, 0.55]))
    u = np.array([0.3, -0.7, 0.45])

    def parts(qq):
        J_phi = (sign * arm.jacobian(qq)[0])[None, :]
        return J_phi, *projections(J_phi)

    J_phi, J_plus, P, Q = parts(q)
    np.testing.assert_allclose(Q @ J_plus, 0.0, atol=1e-12)  # Q J^+ = 0
    np.testing.assert_allclose(J_phi @ Q, 0.0, atol=1e-12)
    np.testing.assert_allclose(Q @ Q, Q, atol=1e-12)
    assert np.linalg.matrix_rank(Q) == 2  # n - m
    dJ_phi = (sign * arm.jacobian_dot(q, u)[0])[None, :]
    dJ_plus, dQ = projections_dot(J_phi, dJ_phi)
    h = 1e-6
    un = np.linalg.norm(u)
    plus, minus = parts(q + h * u / un), parts(q - h * u / un)
    np.testing.assert_allclose(dQ, un * (plus[3] - minus[3]) / (2 * h), atol=1e-8)
    np.testing.assert_allclose(dJ_plus, un * (plus[1] - minus[1]) / (2 * h), atol=1e-8)
    # d/dt (Q J^+) = 0 along any motion
    np.testing.assert_allclose(dQ @ J_plus + Q @ dJ_plus, 0.0, atol=1e-10)


class _TranscribedLaw:
    """Paper 000's (9)-(24) transcribed with numpy matrices (projections, projections_dot): the
    oracle of the law's step, which applies the rank-1 projections to vectors."""

    def __init__(self, arm, sign, plane, offset, T, g, velocity, filter_tc=0.02):
        self.arm, self.sign, self.plane, self.offset, self.T, self.g = (
            arm, sign, plane, offset, T, g,
        )  # fmt: skip
        self.velocity, self.alpha = velocity, T / (T + filter_tc)

    def reset(self, q0):
        self.q_hat, self.v, self.q_prev, self.dq_filt = np.array(q0), np.zeros(3), q0, np.zeros(3)
        self.w = self.dF = 0.0

    def torque(self, q, lam, x_d, dx_d, ddx_d, lam_d, constrained):
        arm, g, T, k, kd = self.arm, self.g, self.T, self.g["Lambda"], self.g["k_d"]
        q_d = arm.ik(x_d - self.offset)
        J = arm.jacobian(q_d)
        dq_d = np.linalg.solve(J, dx_d)
        ddq_d = np.linalg.solve(J, ddx_d - arm.jacobian_dot(q_d, dq_d) @ dq_d)
        if self.velocity == "observer":
            z = q - self.q_hat  # (6)
            dq_hat = self.v + (k + kd) * z  # (23)
            dq_o = dq_hat - k * z  # (15)
        else:
            self.dq_filt = self.dq_filt + self.alpha * ((q - self.q_prev) / T - self.dq_filt)
            self.q_prev = self.q_hat = q
            z, dq_hat, dq_o = np.zeros(3), self.dq_filt, self.dq_filt
        a_pos = dq_d - k * (self.q_hat - q_d)
        r_acc = ddq_d - k * (dq_hat - dq_d)
        if constrained:
            J_phi = (self.sign * arm.jacobian(q)[0])[None, :]
            J_plus, _, Q = projections(J_phi)
            dJ_phi = (self.sign * arm.jacobian_dot(q, dq_o)[0])[None, :]
            dJ_plus, dQ = projections_dot(J_phi, dJ_phi)
            dlam = lam - lam_d
            phi_f = g["B"] * self.w
            zeta = -g["A"] * phi_f + g["B"] * dlam
            dp = self.sign * (arm.fk(q)[0] + self.offset[0] - self.plane)
            b = -g["beta"] * dp + g["xi_bar"] * phi_f + g["xi"] * self.dF
            dq_r = Q @ a_pos + J_plus[:, 0] * b  # (9)
            ddq_r = (
                Q @ r_acc
                + J_plus[:, 0] * (g["xi_bar"] * zeta + g["xi"] * dlam)
                + dQ @ a_pos
                + dJ_plus[:, 0] * b
            )  # (18)
            f_term = J_phi[0] * (lam_d + zeta / g["B"] - g["K_F"] * self.dF)
            eA = np.exp(-g["A"] * T)
            self.w = eA * self.w + (1.0 - eA) / g["A"] * dlam
            self.dF = self.dF + T * dlam
        else:
            dq_r, ddq_r, f_term = a_pos, r_acc, np.zeros(3)
        tau = arm.inverse_dynamics(q, dq_r, ddq_r) - g["K_R"] * (dq_o - dq_r) - f_term  # (21)
        if self.velocity == "observer":
            self.q_hat = self.q_hat + T * dq_hat
            self.v = self.v + T * (ddq_r + kd * k * z)
        return tau


@pytest.mark.parametrize("velocity", ["observer", "numdiff"])
@pytest.mark.parametrize("i", [0, 1])
def test_law_step_is_the_transcribed_equations(i, velocity):
    """The law's step (Q a = a - J^+ (j a), rank-1 dJ^+ and dQ applied to vectors) gives the
    torques and observer states of the matrix transcription of (9)-(24) over free and
    constrained steps."""
    arm, sign = _models()[i], (-1.0, 1.0)[i]
    gains = CooperativeObserverPolicy._arm_gains(SimpleNamespace(gains=PAPER_GAINS), i + 1)
    args = (arm, sign, (B1, B2)[i], np.array([(0.02, -0.02)[i], 0.0, 0.0]), 0.009, gains)
    law, ref = CooperativeArmLaw(*args, velocity=velocity), _TranscribedLaw(*args, velocity)
    rng = np.random.default_rng(i)
    x0 = np.array([(B1, B2)[i], 0.03, 0.55])
    q = arm.ik(x0 - args[3])
    law.reset(q)
    ref.reset(q)
    for step in range(40):
        q = q + rng.normal(0.0, 2e-3, 3)
        x_d = x0 + 0.01 * np.sin(0.1 * step + np.arange(3))
        dx_d, ddx_d = rng.normal(0.0, 0.05, 3), rng.normal(0.0, 0.5, 3)
        lam, lam_d, constrained = 10.0 + rng.normal(), 10.0, step >= 10
        tau = law.torque(q.tolist(), lam, x_d, dx_d, ddx_d, lam_d, constrained)
        np.testing.assert_allclose(tau, ref.torque(q, lam, x_d, dx_d, ddx_d, lam_d, constrained),
                                   rtol=1e-9, atol=1e-9)  # fmt: skip
        np.testing.assert_allclose(law.q_hat, ref.q_hat, rtol=1e-12, atol=1e-12)
        np.testing.assert_allclose([law.w, law.dF], [ref.w, ref.dF], rtol=1e-12, atol=1e-15)
    assert law.constrained and np.any(np.asarray(law.dq_o) != 0.0)


def test_gains_set_mid_episode_reach_the_laws():
    """set_gains between steps (the GainSchedule wrapper's route) changes the next torques."""
    env = gym.make(ENV_ID, schedule="circle", time_scale=0.2)
    obs, _ = env.reset(seed=0)
    policy = contactgym.make_baseline(env, "observer")
    policy.reset(seed=0)
    for _ in range(5):
        obs, *_ = env.step(policy(obs))
    same, changed = (contactgym.make_baseline(env, "observer") for _ in range(2))
    for twin in (same, changed):  # two copies of the policy in the middle of the episode
        twin.reset(seed=0)
        twin.laws = copy.deepcopy(policy.laws)
    changed.set_gains(K_R1=(0.0, 0.0, 0.0), K_F=0.0)
    assert not np.any(changed.laws[0].g["K_R"]) and changed.laws[1].g["K_F"] == 0.0
    action = policy(obs)
    assert np.array_equal(same(obs), action) and not np.array_equal(changed(obs), action)
    env.close()


# ---------------------------------------------------------------------- force readout oracle
def test_reported_force_is_the_force_the_pads_feel():
    """Static squeeze of the fixed box with tau = g(q) - J_phi^T f: at rest J^T F = g - tau, so
    the normal force each pad feels is f and its tangential force is zero."""
    env = CooperativeGraspEnv(schedule="circle", force_noise=0.0)
    env.reset(seed=0, options={"start_noise": 0.0})
    u = env.unwrapped
    arms = u.models
    f_cmd = 12.0
    for _ in range(150):
        q = u._q_true
        tau = []
        for i in range(2):
            qi = q[3 * i : 3 * i + 3]
            J_phi = u.signs[i] * arms[i].jacobian(qi)[0]
            tau.append(arms[i].gravity(qi) - J_phi * f_cmd)
        obs, *_ = env.step(np.concatenate(tau) / u.limits)
    np.testing.assert_allclose(obs["force"], [f_cmd, f_cmd], rtol=2e-3)
    assert np.max(np.abs(obs["force_xyz"][[1, 2, 4, 5]])) < 0.05
    np.testing.assert_allclose(obs["force_xyz"][[0, 3]], [-f_cmd, f_cmd], rtol=2e-3)
    env.close()


# ------------------------------------------------------------------------- closed loop
def test_seeded_runs_repeat_bitwise():
    logs = []
    for _ in range(2):
        env = gym.make(ENV_ID, schedule="circle", time_scale=0.2)
        _run(env, "observer", seed=3, steps=120)
        logs.append(env.unwrapped.episode_log)
        env.close()
    for k in ("q", "force", "tau", "box"):
        assert np.array_equal(np.asarray(logs[0][k]), np.asarray(logs[1][k])), k


@pytest.mark.parametrize("shared", [False, True])
def test_observer_carries_the_object_round_the_circle(shared):
    env = gym.make(ENV_ID, schedule="circle", time_scale=0.2, shared_sensor=shared)
    _, info, steps, (term, trunc) = _run(env, "observer", seed=0)
    assert trunc and not term and steps == env.unwrapped.episode_length()
    m = info["episode_metrics"]
    assert m["success"] and not m["dropped"] and not m["unstable"]
    assert m["cart_err_rms_circle_mm"] < 5.0
    assert m["force_err_rms_N_1"] < 1.0 and m["force_err_rms_N_2"] < 1.0
    assert m["observer_err_max_deg"] < 1.0
    log = env.unwrapped.episode_log
    assert log["t"].shape[0] == log["q"].shape[0] and log["t_diag"].size > 0
    assert log["q_ref"].shape == log["q"].shape and log["diag_z"].shape == (log["t_diag"].size, 6)
    models, k = env.unwrapped.models, log["t"].size // 2  # q_ref: the IK of the pad reference
    pads = log["x_ref"][k] - env.unwrapped._offsets6
    q_ref = np.concatenate([models[0].ik(pads[:3]), models[1].ik(pads[3:])])
    np.testing.assert_array_equal(log["q_ref"][k], q_ref)
    env.close()


def test_substep_force_window_is_the_same_through_the_per_pad_queries():
    """The substep sums read all contacts with one scene query; a pad-box pair reported the
    other way round (box as body A) makes them use the per-pad queries: the same forces."""
    logs = []
    for swapped in (False, True):
        env = gym.make(ENV_ID, schedule="circle", time_scale=0.2)
        u = env.unwrapped
        obs, _ = env.reset(seed=0)
        policy = contactgym.make_baseline(env, "observer")
        policy.reset(seed=0)
        if swapped:
            scene = u.pad_forces._contact_points
            r = u.robots[0]
            fake = (0, u.box, r.body, -1, r.tip_link) + (0.0,) * 9

            def query(*args, _scene=scene, _fake=fake):
                return _scene(*args) + ((_fake,) if not args else ())

            u.pad_forces._contact_points = query
        for _ in range(60):
            obs, *_ = env.step(policy(obs))
        logs.append(u.episode_log["force_xyz"])
        env.close()
    assert np.abs(logs[0]).max() > 5.0  # the pads squeeze the box
    assert np.array_equal(logs[0], logs[1])


def test_dropping_the_object_is_reported():
    """A slippery box under zero torques (the arms collapse): the box falls and the episode ends
    with info["dropped"]."""
    env = gym.make(ENV_ID, schedule="circle", time_scale=0.2)
    env.reset(seed=0, options={"friction": 0.01})
    info = {}
    for _ in range(400):
        _, reward, term, _, info = env.step(np.zeros(6))
        if term:
            break
    assert term and info["dropped"] and reward == -100.0
    assert info["reward_terms"] == {"drop": -100.0}
    assert info["episode_metrics"]["dropped"] and not info["episode_metrics"]["success"]
    env.close()


def test_evaluation_cases_contract():
    full = evaluation_cases()
    assert {c["baseline"] for c in full} == {"observer", "numdiff"}
    bars = [c for c in full if "encoder" not in c["scenario"] and "shared" not in c["scenario"]]
    assert all(c["seeds"] == [0, 1, 2, 3, 4] for c in bars)
    assert all(c["env_kwargs"]["schedule"] == "full" for c in full)
    hardware = [c for c in full if c.get("conditions") == "hardware"]
    assert {c["scenario"] for c in hardware if c["seeds"] == [0, 1, 2, 3, 4]} == {
        "hardware_full_80s_own_sensor_observer",
        "hardware_full_80s_own_sensor_numdiff",
    }
    assert full[: -len(hardware)] == [c for c in full if "conditions" not in c]  # ideal first
    quick = evaluation_cases(quick=True)
    assert {c["baseline"] for c in quick if c.get("conditions") == "hardware"} == {
        "observer",
        "numdiff",
    }
    for case in quick:
        assert "conditions" not in case["env_kwargs"] and case["seeds"] == [0]
        gym.make(ENV_ID, conditions=case.get("conditions", "ideal"), **case["env_kwargs"]).close()
    entries = robustness_cases()
    assert {e["baseline"] for e in entries} == {"observer", "numdiff"}
    for e in entries:
        assert e["seeds"] == [0] and e["metric"] == "force_err_rms_N" and e["metric_label"]
        env = gym.make(ENV_ID, **e["env_kwargs"], force_noise=0.5, friction=0.3)
        env.reset(seed=0)
        assert env.unwrapped.episode_length() < 1200  # seconds of wall time per cell
        env.close()


# --------------------------------------------------------------------------- conditions
def test_ideal_profile_is_v0_and_hardware_draws_box_and_friction():
    """The ideal profile's values are v0's defaults and draw nothing; the hardware profile draws
    the box mass and friction per episode (seeded) inside the documented ranges."""
    env = CooperativeGraspEnv(schedule="circle")
    _, info = env.reset(seed=0)
    assert info["conditions"] == {
        "encoder_resolution": 0.0,
        "force_noise": 0.1,
        "force_bias": 0.0,
        "box_mass": 0.3,
        "friction": 0.8,
    }
    assert (env.box_mass, env.friction) == (0.3, 0.8)
    env.close()
    hw = gym.make(ENV_ID, schedule="circle", conditions="hardware")
    drawn = [hw.reset(seed=s)[1]["conditions"] for s in (0, 1, 0)]
    assert drawn[0] == drawn[2] and drawn[0] != drawn[1]
    ranges = {c.name: c.hardware for c in CONDITIONS if isinstance(c.hardware, Range)}
    assert set(ranges) == {"box_mass", "friction"}
    for c in drawn:
        for name, r in ranges.items():
            assert r.low <= c[name] <= r.high
    assert drawn[0]["force_noise"] == 0.5 and drawn[0]["encoder_resolution"] > 0
    u = hw.unwrapped
    assert (u.box_mass, u.friction) == (drawn[0]["box_mass"], drawn[0]["friction"])
    obs, _ = hw.reset(seed=0)
    res = drawn[0]["encoder_resolution"]
    np.testing.assert_allclose(obs["q"] / res, np.round(obs["q"] / res), atol=1e-6)  # counts
    assert np.abs(obs["q"] - u._q_true).max() <= 0.5 * res + 1e-12
    hw.close()


def test_ideal_runs_are_unchanged():
    """The ideal profile gives v0's episodes: numbers of a short run pinned before the
    conditions existed (both baselines, circle at x0.2, seed 0, 150 steps)."""
    pinned = {
        "observer": (5414.479815409359, 1478.6243836926324),
        "numdiff": (5736.15854438176, 1416.9873237100464),
    }
    for baseline, (tau_abs, force_sum) in pinned.items():
        env = gym.make(ENV_ID, schedule="circle", time_scale=0.2)
        _run(env, baseline, seed=0, steps=150)
        log = env.unwrapped.episode_log
        assert np.abs(log["tau"]).sum() == pytest.approx(tau_abs, rel=1e-12, abs=0.0)
        assert log["force_true"].sum() == pytest.approx(force_sum, rel=1e-12, abs=0.0)
        env.close()


def test_baselines_read_the_nominal_conditions_only():
    """The sensor additions are sized from env.nominal_conditions (the rated values, a range's
    middle), never from an episode's drawn or optioned values; the ideal profile has none."""
    ideal = gym.make(ENV_ID, schedule="circle")
    ideal.reset(seed=0)
    for baseline in ("observer", "numdiff"):
        policy = contactgym.make_baseline(ideal, baseline)
        policy.reset()
        assert policy.context.conditions is ideal.unwrapped.nominal_conditions
        assert (policy.tare, policy.force_filter, policy.force_cutoff) == (None, None, 0.0)
    ideal.close()
    hw = gym.make(ENV_ID, schedule="circle", conditions="hardware")
    nominal = hw.unwrapped.nominal_conditions
    assert (nominal.box_mass, nominal.friction) == pytest.approx((0.3, 0.8))
    cutoffs = []
    for options in ({}, {"force_noise": 2.0, "force_bias": 0.0, "box_mass": 0.2}):
        hw.reset(seed=3, options=options)  # an episode's values: the baseline must not see them
        policy = contactgym.make_baseline(hw, "observer")
        policy.reset()
        assert policy.context.conditions is nominal and policy.tare is not None
        cutoffs.append(policy.force_cutoff)
    assert cutoffs[0] == cutoffs[1] == pytest.approx(1.41, abs=0.01)  # the 0.5 N sensor
    hw.close()
    rated = gym.make(ENV_ID, schedule="circle", force_noise=2.0)  # a rated 2 N sensor
    rated.reset(seed=0)
    policy = contactgym.make_baseline(rated, "numdiff")
    policy.reset()
    assert policy.force_cutoff == 1.0 and policy.tare is None  # the floor
    rated.close()


def test_force_cutoff_and_low_pass():
    """The cut-off brings white noise of std sigma to the target std: a / (2 - a) sigma^2 =
    target^2 (checked on samples through LowPass), with a floor; none at sigma <= target."""
    T = 0.009
    assert force_cutoff_hz(0.1, 0.1, 1.0, T) == 0.0 and force_cutoff_hz(0.0, 0.1, 1.0, T) == 0.0
    fc = force_cutoff_hz(0.5, 0.1, 0.0, T)
    a = LowPass(T, fc).alpha
    assert a / (2 - a) * 0.5**2 == pytest.approx(0.1**2, rel=1e-12)
    assert force_cutoff_hz(0.5, 0.1, 3.0, T) == 3.0
    lp = LowPass(T, fc)
    x = np.random.default_rng(0).normal(0.0, 0.5, (20000, 2))
    y = np.array([lp.update(row) for row in x.tolist()])
    assert y[0].tolist() == x[0].tolist()  # starts at its first sample
    assert np.std(y[1000:]) == pytest.approx(0.1, rel=0.05)


def test_tare_takes_the_sensor_offsets_in_free_motion():
    """SensorTare: the mean of each sensor's readings while its window is open, held after; on
    the hardware profile the observer's tare finds the drawn offsets of the normal axes."""
    tare = SensorTare(2)
    assert tare.update([1.0, 2.0], [True, False]) == [0.0, 2.0]
    assert tare.update([3.0, 2.5], [True, True]) == [1.0, 0.0]
    assert tare.update([9.0, 9.0], [False, False]) == [7.0, 6.5]
    assert tare.update([9.0, 9.0], [True, True]) == [7.0, 6.5]  # closed windows stay closed
    env = gym.make(ENV_ID, conditions="hardware", time_scale=0.25)
    u = env.unwrapped
    policy = contactgym.make_baseline(env, "observer")
    obs, _ = env.reset(seed=2)
    policy.reset(seed=2)
    for _ in range(300):  # past the window (~1.3 s), before the grasp (2.5 s)
        obs, *_ = env.step(policy(obs))
    assert policy.tare.closed == [True, True] and min(policy.tare.counts) > 100
    bias = [-u._force_bias[0], u._force_bias[3]]  # compression-positive normal components
    np.testing.assert_allclose(policy.tare.offsets, bias, atol=0.15)
    env.close()


@pytest.mark.parametrize("baseline", ["observer", "numdiff"])
def test_baselines_hold_the_box_under_hardware_conditions(baseline):
    """The hardware profile (counting encoders, a 0.5 N sensor with an offset, a drawn box
    mass and pad friction), the full schedule at a quarter of its time: no drop, no implausible
    force, a force error well under 1 N RMS."""
    env = gym.make(ENV_ID, conditions="hardware", time_scale=0.25)
    _, info, steps, (term, trunc) = _run(env, baseline, seed=0)
    m = info["episode_metrics"]
    assert trunc and not term and m["success"] and not m["implausible_force"]
    assert m["force_err_rms_N"] < 1.0 and m["cart_err_rms_mm"] < 3.0
    env.close()


def test_rgb_array_render():
    env = gym.make(ENV_ID, schedule="circle", render_mode="rgb_array")
    env.reset(seed=0)
    frame = env.render()
    assert frame.shape == (240, 320, 3) and frame.dtype == np.uint8
    env.close()
