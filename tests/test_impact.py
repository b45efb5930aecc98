"""Impact-v0 / ArmImpact-v0 (paper 003): exact model, oracle checks, switching law, env contract."""

from __future__ import annotations

import gymnasium as gym
import numpy as np
import pytest
from gymnasium.utils.env_checker import check_env

import contactgym
from contactgym.controllers.impedance import (
    DampingReadjust,
    ImpedanceLoop,
    MassSwitching,
    StopSwitching,
    held_damping_factor,
    make_fixed,
    make_mass_switching,
)
from contactgym.envs.impact import ArmImpactEnv, ImpactEnv, evaluation_cases
from contactgym.models.impact import (
    Wall,
    coefficient_of_restitution,
    impact_metrics,
    impedance_response,
)
from contactgym.reports.impact import exact_sampled_run

IMPACT, ARM = "contactgym/Impact-v0", "contactgym/ArmImpact-v0"


def run(env, baseline="fixed", seed=0, options=None, **gains):
    obs, _ = env.reset(seed=seed, options=options)
    policy = contactgym.make_baseline(env, baseline, **gains)
    policy.reset(seed=seed)
    actions = []
    while True:
        a = policy(obs)
        actions.append(a)
        obs, _, terminated, truncated, info = env.step(a)
        if terminated or truncated:
            return info["episode_metrics"], env.unwrapped.episode_log, np.array(actions)


# ------------------------------------------------------------------------- exact model
def test_exact_model_matches_closed_form_damped_oscillator():
    """No controller (ff = 0, B_d = 0): x = v0/wd e^{-s t} sin(wd t) until the force is zero."""
    K, B, m, v0 = 1e6, 10.0, 10.0, 0.1
    r = impedance_response(M_d=m, B_d=0.0, ff=0.0, wall=Wall(K, B), v0=v0, duration=0.012)
    s, wd = B / (2 * m), np.sqrt(K / m - (B / (2 * m)) ** 2)
    t = r["t"]
    x = v0 / wd * np.exp(-s * t) * np.sin(wd * t)
    v = v0 * np.exp(-s * t) * (np.cos(wd * t) - s / wd * np.sin(wd * t))
    f = K * x + B * v
    inside = np.cumprod(f > 0).astype(bool)  # the first contact phase
    np.testing.assert_allclose(r["force"][inside], f[inside], rtol=1e-9, atol=1e-9)
    # the oracle of docs/papers.md PB2: 315.45 N, 9.925 ms, COR 0.99505
    m_ = impact_metrics(t, r["force"], r["in_contact"], 100.0)
    assert m_["peak_force_N"] == pytest.approx(315.45, abs=0.01)
    assert m_["contact_duration_ms"] == pytest.approx(9.925, abs=0.002)
    assert coefficient_of_restitution(r["v"], r["in_contact"]) == pytest.approx(0.99505, abs=1e-5)


def test_wall_is_unilateral():
    w = Wall(1e6, 10.0, 0.0)
    assert w.force(-1e-6, 1.0) == 0.0  # not touching
    assert w.force(1e-6, -1.0) == 0.0  # touching but pulling: no force
    assert w.force(1e-4, 0.0) == pytest.approx(100.0)


# ------------------------------------------------------------------------- oracle: PyBullet
def test_fixed_impact_matches_exact_model_at_default_settings():
    env = gym.make(IMPACT, duration=0.015)
    m, log, _ = run(env, "fixed")
    # +0.007 %, +0.001 % at the default 2 us x 5 (+0.035 %, -0.08 % at 10 us x 1)
    assert abs(m["peak_err_vs_exact_pct"]) < 0.02
    assert abs(m["duration_err_vs_exact_pct"]) < 0.02
    ref = impedance_response(10.0, 1.0, 0.0, 100.0, Wall(), 0.1, 0.015, 1e-6)
    cor_env = coefficient_of_restitution(log["velocity"], log["in_contact"])
    cor_ref = coefficient_of_restitution(ref["v"], ref["in_contact"])
    # ring-down: measured COR 0.9918 vs 0.9927 exact (damping ratio 0.00263 vs 0.00232: Bullet's
    # compliant contact adds ~13 % at the default 2 us step, 16 % at 10 us); bound it at 0.2 %
    assert abs(cor_env - cor_ref) < 2e-3
    env.close()


def test_reported_contact_force_is_the_force_the_robot_feels():
    """Newton on the slider. One physics step per period: m (v_{k+1} - v_k)/dt = u_k - F_c,k+1
    with the sensor's F_c. At the default 5 physics steps per period the reported force is the
    sample at the period's end, and the period's mean felt force (the impulse) lies between
    two successive samples (the force is monotone within 10 us except at its peak)."""
    for physics in ({"steps_per_control": 1}, None):
        env = ImpactEnv(duration=0.004, physics=physics)
        m, log, actions = run(env, "fixed")
        dt, mass = env.settings.control_dt, env.model.mass
        u = actions[:, 0].astype(float) * env.torque_limit[0]
        felt = u - mass * np.diff(log["velocity"]) / dt
        fc = log["force"]
        assert fc.max() > 100
        if physics is not None:
            np.testing.assert_allclose(felt, fc[1:], rtol=1e-6, atol=1e-6 * fc.max())
        else:
            assert env.settings.steps_per_control == 5
            lo, hi = np.minimum(fc[:-1], fc[1:]), np.maximum(fc[:-1], fc[1:])
            assert np.all(felt >= lo - 1e-3) and np.all(felt <= hi + 1e-3)
            assert np.abs(felt - fc[1:]).max() > 0.01  # the mean is not the end sample
        env.close()


def test_switching_env_matches_exact_sampled_loop():
    """The same policy on PyBullet and on the exact plant, both sampled at 10 us."""
    env = gym.make(IMPACT, duration=0.03)
    m, _, _ = run(env, "mass_switching")
    ref = exact_sampled_run(make_mass_switching, duration=0.03, T=1e-5)
    ex = impact_metrics(ref["t"], ref["force"], ref["in_contact"], 100.0)
    assert m["peak_force_N"] == pytest.approx(ex["peak_force_N"], rel=0.01)
    assert m["settling_time_ms"] == pytest.approx(ex["settling_time_ms"], rel=0.05)
    assert m["contact_losses"] == 0 and m["switches"] > 0
    env.close()


def test_arm_decoupling_reproduces_the_1dof_impact():
    env = gym.make(ARM, duration=0.015)
    m, _, actions = run(env, "fixed")
    # +0.004 %, +0.001 % at the default 2 us x 5 (+0.03 %, +0.001 % at 10 us x 1)
    assert abs(m["peak_err_vs_exact_pct"]) < 0.02
    assert abs(m["duration_err_vs_exact_pct"]) < 0.02
    assert np.max(np.abs(actions)) < 1.0  # no torque saturation at the default torque_scale
    env.close()


# ------------------------------------------------------------------------- switching law
def test_switching_law_selects_M_min_exactly_when_v_a_negative():
    law = MassSwitching(1.0, 10.0)
    values = [-2.0, -1e-12, 0.0, 1e-12, 3.0]
    for v in values:
        for a in values:
            before = law.M
            M = law.select(v, a)
            if v * a < 0:
                assert M == 1.0
            elif v * a > 0:
                assert M == 10.0
            else:
                assert M == before  # hold (37)


def test_policy_applies_the_switching_law_to_the_measured_signals():
    env = ImpactEnv(duration=0.01)
    obs, _ = env.reset(seed=0)
    policy = contactgym.make_baseline(env, "mass_switching")
    policy.reset(seed=0)
    rng = np.random.default_rng(1)
    for _ in range(50):
        o = dict(obs)
        o["velocity"] = np.array([rng.normal()])
        o["acceleration"] = np.array([rng.normal()])
        policy(o)
        expected = 1.0 if o["velocity"][0] * o["acceleration"][0] < 0 else 10.0
        assert env.telemetry["M_d"] == expected
    env.close()


def test_readjust_literal_and_minimal_updates():
    for mode in ("literal", "minimal"):
        r = DampingReadjust(1.0, 1.0, mode, margin=1.0, max_updates=1)
        assert r.damping(0.0, True, False) == 1.0  # first reduction phase: nominal
        assert r.damping(0.001, False, True) == 1.0  # rising phase: nominal, w measured
        w = np.pi / (2 * 0.001)
        assert r.omega_hat == pytest.approx(w)
        expected = 1.0 + 4 * w**2 if mode == "literal" else np.sqrt(1.0 + 4 * w**2)
        assert r.damping(0.005, True, False) == pytest.approx(expected)  # next reduction phase


def test_stop_switching_rule():
    s = StopSwitching(velocity_noise=0.01, factor=3.0)
    assert not s.update(0.1, True)  # first switch: no complete phase yet
    assert not s.update(0.05, False)
    assert not s.update(0.02, True)  # phase max 0.1 >= 0.03
    assert not s.update(0.02, False)
    assert s.update(0.01, True)  # phase max 0.02 < 0.03: stop
    assert not StopSwitching(0.0).update(0.0, True)  # no noise: never stops


def test_held_damping_discretisation_is_exact_for_K_d_zero():
    M, B, T, ff, v = 1.0, 4e6, 1e-5, 100.0, 0.05
    loop = ImpedanceLoop(M, B, 0.0, ff, dt=T)
    a = loop.accel([0.0], [v], [0.0])[0]
    v_inf = ff / B
    v_T = v_inf + (v - v_inf) * np.exp(-B * T / M)
    assert a * T == pytest.approx(v_T - v, rel=1e-12)
    assert held_damping_factor(0.0) == 1.0


def test_act_impedance_matches_schedule_and_drives_the_loop():
    env = ImpactEnv(duration=0.01)
    obs, _ = env.reset(seed=0)
    policy = contactgym.make_baseline(env, "fixed")
    policy.reset(seed=0)
    np.testing.assert_array_equal(policy(obs), policy.act_impedance(obs, 10.0, 1.0))
    assert not np.array_equal(policy(obs), policy.act_impedance(obs, 1.0, 1.0))
    env.close()


# ------------------------------------------------------------------------- env contract
@pytest.mark.parametrize("cls", [ImpactEnv, ArmImpactEnv])
def test_check_env(cls):
    env = cls(duration=0.002)
    check_env(env, skip_render_check=True)
    env.close()


@pytest.mark.parametrize("env_id", [IMPACT, ARM])
def test_check_env_via_make(env_id):
    env = gym.make(env_id, duration=0.002)
    check_env(env.unwrapped, skip_render_check=True)
    env.close()


@pytest.mark.parametrize("env_id", [IMPACT, ARM])
def test_seeded_runs_repeat_bitwise(env_id):
    logs = []
    for _ in range(2):
        env = gym.make(env_id, duration=0.004, velocity_noise=0.01, acceleration_noise=10.0)
        m, log, actions = run(env, "mass_switching", seed=7, options={"randomize": True})
        logs.append((log, actions, m))
        env.close()
    (l1, a1, m1), (l2, a2, m2) = logs
    np.testing.assert_array_equal(a1, a2)
    for k in l1:
        np.testing.assert_array_equal(l1[k], l2[k])
    assert m1["K_e"] == m2["K_e"]


def test_randomize_ranges_and_explicit_options():
    env = ImpactEnv(duration=0.001)
    for seed in range(5):
        env.reset(seed=seed, options={"randomize": True})
        p = env.episode_params
        assert 1e4 <= p["K_e"] <= 1e6 and 1.0 <= p["B_e"] <= 100.0
        assert 0.05 <= p["v0"] <= 0.2 and abs(p["x_e"]) <= 0.01
    env.reset(seed=0, options={"randomize": True, "K_e": 5e5})
    assert env.episode_params["K_e"] == 5e5
    env.reset(seed=0, options={"K_e": 2e5, "B_e": 20.0, "v0": 0.15, "x_e": 0.005})
    assert env.episode_params == {"K_e": 2e5, "B_e": 20.0, "v0": 0.15, "x_e": 0.005, "ff": 100.0}
    # the per-episode contact parameters reach the physics
    assert env.world.settings.global_cfm == pytest.approx(1 / 20.0)
    assert env.world.settings.contact_erp == pytest.approx(2e5 * env.world.dt / 20.0)
    env.close()


@pytest.mark.parametrize(
    "options",
    [
        {"stiffness": 1e6},
        {"K_e": -1.0},
        {"K_e": float("nan")},
        {"B_e": 0.0},
        {"v0": "fast"},
        {"v0": 0.0},
        {"randomize": 1},
        {"x_e": 1.0},
        "K_e=1e6",
    ],
)
def test_malformed_options_raise(options):
    env = ImpactEnv(duration=0.001)
    with pytest.raises(ValueError):
        env.reset(seed=0, options=options)
    env.close()


def test_malformed_constructor_arguments_raise():
    with pytest.raises(ValueError):
        ImpactEnv(noise=True)  # the former argument: velocity_noise + acceleration_noise
    with pytest.raises(ValueError):
        ImpactEnv(velocity_noise=-1.0)
    with pytest.raises(ValueError):
        ImpactEnv(force_noise=float("nan"))
    with pytest.raises(ValueError):
        ImpactEnv(duration=0.0)
    with pytest.raises(ValueError):
        ArmImpactEnv(torque_scale=0.0)
    env = ImpactEnv(duration=0.001)
    env.reset(seed=0)
    with pytest.raises(ValueError):
        env.step(np.array([np.nan], np.float32))
    with pytest.raises(ValueError):
        contactgym.make_baseline(env, "fixed", M_d=-1.0)
    env.close()


def test_noise_is_bounded_and_uniform():
    env = ImpactEnv(duration=0.01, velocity_noise=0.01, acceleration_noise=10.0)
    m, log, _ = run(env, "fixed", seed=3)
    dv = log["velocity_measured"] - log["velocity"]
    da = log["acceleration_measured"] - log["acceleration"]
    assert np.max(np.abs(dv)) <= 0.01 and np.max(np.abs(da)) <= 10.0
    assert np.std(dv) == pytest.approx(0.01 / np.sqrt(3), rel=0.1)
    env.close()


def test_evaluation_cases_contract():
    cases = evaluation_cases(quick=True)
    names = contactgym.list_baselines(IMPACT)
    for c in cases:
        assert set(c) >= {"scenario", "baseline", "env_kwargs", "reset_options", "seeds", "paper"}
        assert c["baseline"] in names and "conditions" not in c["env_kwargs"]
        gym.make(c["env_id"], **c["env_kwargs"], conditions=c.get("conditions", "ideal")).close()
    assert (
        len(
            [c for c in evaluation_cases() if c["scenario"].startswith("randomized: fixed")][0][
                "seeds"
            ]
        )
        == 50
    )


def test_make_fixed_is_the_paper_default():
    env = ImpactEnv(duration=0.001)
    env.reset(seed=0)
    p = make_fixed(env)
    assert (p.gains["M_d"], p.gains["B_d"], p.gains["K_d"]) == (10.0, 1.0, 0.0)
    assert set(p.gain_ranges) >= {"M_min", "M_max", "B_d", "K_d"}
    env.close()


def test_short_reproduction_of_the_fig5_and_fig7_orderings():
    """Short version of evaluation_cases (50 us step, 40 ms): the paper's orderings hold."""
    kw = {"duration": 0.04, "physics": {"dt": 5e-5, "steps_per_control": 1}}
    res = {}
    for bl in (
        "switching_Mmin_10p0",
        "switching_Mmin_5p0",
        "mass_switching",
        "switching_Mmin_0p1",
        "fixed_light",
        "mass_switching_readjust_literal",
    ):
        env = gym.make(IMPACT, **kw)
        res[bl], _, _ = run(env, bl)
        env.close()
    peaks = [res[b]["peak_force_N"] for b in list(res)[:4]]
    assert all(a > b for a, b in zip(peaks, peaks[1:], strict=False))  # Fig. 5
    sw, lit = res["mass_switching"], res["mass_switching_readjust_literal"]
    assert sw["peak_force_N"] < res["fixed_light"]["peak_force_N"]  # Fig. 7 c < b < a
    assert res["fixed_light"]["peak_force_N"] < res["switching_Mmin_10p0"]["peak_force_N"]
    assert sw["contact_losses"] == 0 and res["fixed_light"]["contact_losses"] > 0
    assert lit["settling_time_ms"] < sw["settling_time_ms"] < 25.0  # Fig. 7 d < c


# ------------------------------------------------------------------------- hot-path equivalence
@pytest.mark.parametrize("cls", [ImpactEnv, ArmImpactEnv])
def test_packed_observation_holds_each_named_quantity(cls):
    """The observation is one buffer laid out in the space's key order: check every key."""
    env = cls(duration=0.003)
    obs, _ = env.reset(seed=0)
    policy = contactgym.make_baseline(env, "fixed")
    policy.reset(seed=0)
    for _ in range(3):
        obs, _, _, _, info = env.step(policy(obs))
    q, dq = env.robot.state()
    r = env.sensor.read()
    assert obs["time"][0] == info["time"]
    assert obs["force_ref"][0] == env.episode_params["ff"]
    assert obs["normal_force"][0] == r.normal_force == info["contact_force"]
    np.testing.assert_array_equal(obs["position"], env.model.fk(q))
    if cls is ArmImpactEnv:  # J q' on floats: numpy's matmul sums in another order
        np.testing.assert_allclose(
            obs["velocity"], env.model.jacobian(q) @ dq, rtol=1e-12, atol=1e-15
        )
    else:
        np.testing.assert_array_equal(obs["velocity"], env.model.jacobian(q) @ dq)  # no noise
    if cls is ArmImpactEnv:
        np.testing.assert_array_equal(obs["q"], q)
        np.testing.assert_array_equal(obs["dq"], dq)
        np.testing.assert_array_equal(obs["force"], r.force[:2])
    else:
        assert obs["force"][0] == r.force[0]
    assert all(obs[k].dtype == np.float64 for k in obs) and obs in env.observation_space
    assert not env._sane({**obs, "time": np.array([np.nan])})  # the base check on a copy
    env.close()


def test_episode_log_grows_past_the_horizon():
    env = ImpactEnv(duration=2e-5)  # 2 steps, then 3 more
    obs, _ = env.reset(seed=0)
    for _ in range(5):
        obs, _, _, _, info = env.step(np.zeros(1, np.float32))
    log = env.unwrapped.episode_log
    assert len(log["t"]) == 6 and log["in_contact"].dtype == bool
    np.testing.assert_allclose(log["t"], np.arange(6) * 1e-5)
    env.close()


def test_noise_draw_is_generator_uniform():
    """One draw per period reproduces rng.uniform(-b, b, n) for velocity then acceleration."""
    env = ArmImpactEnv(duration=0.001, velocity_noise=0.01, acceleration_noise=10.0)
    env.reset(seed=4)
    rng = np.random.default_rng(11)
    env.np_random = np.random.default_rng(11)
    env._noise_draw()
    np.testing.assert_array_equal(env._nv, rng.uniform(-0.01, 0.01, 3))
    np.testing.assert_array_equal(env._na, rng.uniform(-10.0, 10.0, 3))
    env.close()


def test_held_damping_factor_cache_follows_the_impedance():
    loop = ImpedanceLoop([1.0, 10.0], [4e5, 1.0], 0.0, 0.0, dt=1e-5)
    for M, B in ((1.0, 4e5), (10.0, 4e5), (1.0, 4e5), (1.0, 2.0)):
        loop.set_axis(0, M, B, 0.0)  # what the schedule does each period
        a = loop.accel([0.0, 0.0], [0.1, 0.1], [0.0, 0.0])
        expected = -np.array([B, 1.0]) * 0.1 / [M, 10.0]
        expected = expected * held_damping_factor(np.array([B, 1.0]) * 1e-5 / [M, 10.0])
        np.testing.assert_array_equal(a, expected)


def test_planar_arm_decoupling_and_pose_closed_forms_match_the_model():
    from contactgym.models.arms import PlanarA465Model
    from contactgym.models.plants import PlanarArmPlant
    from contactgym.models.small import solve3

    model = PlanarA465Model()
    plant = PlanarArmPlant(model)
    rng = np.random.default_rng(0)
    for _ in range(20):
        q, dq = rng.normal(size=3), 3 * rng.normal(size=3)
        xdd, F = 100 * rng.normal(size=3), np.r_[100 * rng.normal(size=2), 0.0]
        np.testing.assert_allclose(
            plant.jacobian_dot_dq(q, dq), model.jacobian_dot(q, dq) @ dq, rtol=1e-12, atol=1e-12
        )
        J = model.jacobian(q)
        qdd = np.linalg.solve(J, xdd - model.jacobian_dot(q, dq) @ dq)
        np.testing.assert_allclose(solve3(J, xdd), np.linalg.solve(J, xdd), rtol=1e-10)
        ref = model.inverse_dynamics(q, dq, qdd) - J.T @ F  # (7) by RNEA
        got = plant.torque({"q": q, "dq": dq}, xdd, F)
        np.testing.assert_allclose(got, ref, rtol=1e-11, atol=1e-9)
        pose, vel = plant.pose_velocity(q.tolist(), dq.tolist())  # the env's closed form
        np.testing.assert_array_equal(pose, model.fk(q))
        np.testing.assert_allclose(vel, J @ dq, rtol=1e-12, atol=1e-14)
    with pytest.raises(np.linalg.LinAlgError):
        solve3(np.ones((3, 3)), np.ones(3))


@pytest.mark.parametrize("cls", [ImpactEnv, ArmImpactEnv])
def test_action_check_clips_like_np_clip_on_every_path(cls):
    """float32 and float64 arrays (the base's float fast path) and lists (its array path) are
    clipped to the box exactly as np.clip does, as the floats ``action_floats`` declares;
    NaN/inf raise."""
    env = cls(duration=0.001)
    env.reset(seed=0)
    rng = np.random.default_rng(0)
    n = env.action_space.shape[0]
    for _ in range(50):
        a = rng.uniform(-3, 3, n).astype(np.float32)
        expected = np.clip(a.astype(np.float64), -1.0, 1.0).tolist()
        assert env._validate_action(a) == expected
        assert env._validate_action(a.astype(np.float64)) == expected
        assert env._validate_action(a.tolist()) == expected
        inside = np.clip(a, -1, 1)
        assert env._validate_action(inside) == inside.astype(np.float64).tolist()
    # action_floats: the hook gets Python floats, also from an integer array (the array path)
    ints = env._validate_action(np.ones(n, dtype=np.int64))
    assert ints == [1.0] * n and all(type(v) is float for v in ints)
    for bad in (np.nan, np.inf, -np.inf):
        with pytest.raises(ValueError):
            env._validate_action(np.full(n, bad, np.float32))
    env.close()


# ------------------------------------------------------------------------- skeleton contract
@pytest.mark.parametrize("cls", [ImpactEnv, ArmImpactEnv])
def test_reward_is_the_weighted_force_term(cls):
    """info["reward_terms"] holds the one term; force_weight scales it (the default 1 is the
    relative force error integrated over the period, in ms)."""
    rewards = {}
    for weight in (1.0, 2.5):
        env = cls(duration=0.002, force_weight=weight)
        obs, _ = env.reset(seed=0)
        policy = contactgym.make_baseline(env, "fixed")
        policy.reset(seed=0)
        rewards[weight] = []
        for _ in range(5):
            obs, reward, _, _, info = env.step(policy(obs))
            assert list(info["reward_terms"]) == ["force"]
            assert reward == info["reward_terms"]["force"]
            f, ff, T = info["contact_force"], env.episode_params["ff"], env.settings.control_dt
            assert reward == -weight * (abs(f - ff) / ff * T * 1e3)
            rewards[weight].append(reward)
        env.close()
    np.testing.assert_allclose(np.array(rewards[2.5]), 2.5 * np.array(rewards[1.0]), rtol=1e-15)


@pytest.mark.parametrize("cls", [ImpactEnv, ArmImpactEnv])
def test_controller_context_is_typed_and_knows_no_wall(cls):
    import dataclasses

    from contactgym.envs.impact import ImpactContext, TaskImpedance
    from contactgym.envs.schema import ControllerContext

    env = cls(duration=0.001, K_e=5e5)
    env.reset(seed=0, options={"ff": 50.0})
    ctx = env.controller_context()
    assert isinstance(ctx, ImpactContext) and isinstance(ctx, ControllerContext)
    assert isinstance(ctx.impedance, TaskImpedance)
    with pytest.raises(dataclasses.FrozenInstanceError):
        ctx.ff = 1.0
    names = {f.name for f in dataclasses.fields(ctx)}
    assert not names & {"K_e", "B_e", "wall", "v0"}  # the environment stays unknown
    assert ctx.ff == 50.0 and ctx.dt == env.settings.control_dt
    assert ctx.normal_axis == env.normal_axis and ctx.telemetry is env.telemetry
    assert ctx.impedance.ff[ctx.normal_axis] == (50.0 if cls is ImpactEnv else -50.0)
    assert all(len(getattr(ctx.impedance, k)) == env.n_task for k in ("M_d", "B_d", "x_ref"))
    env.close()


@pytest.mark.parametrize("cls", [ImpactEnv, ArmImpactEnv])
def test_observation_fields_are_documented(cls):
    env = cls(duration=0.001)
    assert set(env.observation_space.spaces) == {f.key for f in cls.observation_fields}
    for f in cls.observation_fields:
        assert f.key in cls.__doc__, f.key
    env.close()


def test_validation_messages_name_the_argument_and_its_range():
    with pytest.raises(ValueError, match=r"argument 'K_e' must be a number in \[1000, 1e\+08\]"):
        ImpactEnv(K_e=10.0)
    with pytest.raises(ValueError, match=r"unknown arguments \['noise'\]"):
        ImpactEnv(noise={"velocity": 0.1})
    with pytest.raises(ValueError, match="argument 'torque_scale'"):
        ArmImpactEnv(torque_scale=-1.0)
    with pytest.raises(ValueError, match=r"unknown arguments \['torque_scale'\]"):
        ImpactEnv(torque_scale=1.0)  # the arm's argument only
    env = ImpactEnv(duration=0.001)
    with pytest.raises(ValueError, match=r"reset option 'v0' must be a number in \(0, 2\] m/s"):
        env.reset(seed=0, options={"v0": 0.0})
    with pytest.raises(ValueError, match=r"unknown reset options \['stiffness'\]"):
        env.reset(seed=0, options={"stiffness": 1e6})
    env.reset(seed=0)
    assert env.noise == {"velocity": 0.0, "acceleration": 0.0}
    env.close()
    env = ImpactEnv(duration=0.001, velocity_noise=0.1, acceleration_noise=10.0)
    env.reset(seed=0)
    assert env.noise == {"velocity": 0.1, "acceleration": 10.0}
    env.close()


def test_episode_length_is_the_duration_in_control_periods():
    """The skeleton's truncation step equals duration / control period for every case."""
    for case in evaluation_cases(quick=True) + evaluation_cases()[:3]:
        env = gym.make(case["env_id"], **case["env_kwargs"])
        env.reset(seed=0, options=dict(case["reset_options"]))
        u = env.unwrapped
        assert u.episode_length() == round(u.duration / u.settings.control_dt), case["scenario"]
        env.close()


# ------------------------------------------------------------------------- conditions, hardware
FAST = {"dt": 5e-5, "steps_per_control": 1}  # the randomised comparisons' 50 us period


def test_ideal_figures_are_pinned_and_the_sensing_gains_change_nothing_there():
    """Values of the code before the conditions (bitwise): the ideal profile, the former
    noise=True as velocity_noise + acceleration_noise with the paper's raw law (sensing=0), and
    a randomised wall (the same draws as the env's former randomize)."""
    kw = {"duration": 0.02, "physics": FAST}
    assert run(gym.make(IMPACT, **kw), "fixed")[0]["peak_force_N"] == 431.1765435186965
    m, _, a = run(gym.make(IMPACT, **kw), "mass_switching")
    assert (m["peak_force_N"], m["settling_time_ms"]) == (207.8593755904118, 18.4)
    # noise-free nominal conditions: no hardware addition, whatever its gains
    _, _, b = run(gym.make(IMPACT, **kw), "mass_switching", sensing=0.0, filter_hz=10.0)
    np.testing.assert_array_equal(a, b)
    noisy = gym.make(IMPACT, **kw, velocity_noise=0.01, acceleration_noise=10.0)
    m = run(noisy, "mass_switching", seed=1, sensing=0.0)[0]
    assert (m["peak_force_N"], m["switches"]) == (214.63840220586772, 12)
    m = run(gym.make(IMPACT, **kw), "mass_switching", seed=3, options={"randomize": True})[0]
    # the wall comes from the conditions' own generator (seeded by the reset's seed)
    assert (m["K_e"], m["peak_force_N"]) == (49274.30913565257, 143.38089189403934)


def test_condition_profiles_and_the_former_randomize_draws():
    from contactgym.envs.impact import CONDITIONS, NOMINAL, RANDOM_RANGES

    ideal, hw = ImpactEnv(duration=0.001), ImpactEnv(duration=0.001, conditions="hardware")
    _, info = ideal.reset(seed=0)
    assert info["conditions"] == {
        **{k: NOMINAL[k] for k in ("K_e", "B_e", "v0", "x_e")},
        "velocity_noise": 0.0,
        "acceleration_noise": 0.0,
        "force_noise": 0.0,
    }
    drawn = [hw.reset(seed=s)[1]["conditions"] for s in range(4)]
    assert all(1e4 <= d["K_e"] <= 1e6 for d in drawn) and len({d["K_e"] for d in drawn}) == 4
    assert {(d["velocity_noise"], d["acceleration_noise"], d["force_noise"]) for d in drawn} == {
        (0.01, 10.0, 0.5)
    }
    assert hw.nominal_conditions.K_e == pytest.approx(1e5)  # the range's geometric middle
    assert hw.controller_context().conditions is hw.nominal_conditions
    # randomize draws K_e, B_e, v0, x_e in that order, as the former env did, from the
    # conditions' own generator (default_rng([seed, stream]): the task's np_random is untouched)
    rng = np.random.default_rng([5, 0x636F6E64])
    ideal.reset(seed=5, options={"randomize": True})
    former = [
        float(np.exp(rng.uniform(np.log(1e4), np.log(1e6)))),
        float(np.exp(rng.uniform(np.log(1.0), np.log(100.0)))),
        float(rng.uniform(0.05, 0.2)),
        float(rng.uniform(-0.01, 0.01)),
    ]
    assert [ideal.episode_params[k] for k in ("K_e", "B_e", "v0", "x_e")] == former
    assert [c.name for c in CONDITIONS][:4] == list(RANDOM_RANGES)
    for cls in (ImpactEnv, ArmImpactEnv):
        assert "| ``force_noise`` | N | 0 | 0.5 |" in cls.__doc__
    ideal.close()
    hw.close()


@pytest.mark.parametrize("cls", [ImpactEnv, ArmImpactEnv])
def test_force_sensor_noise_is_gaussian_on_the_observation_only(cls):
    env = cls(duration=0.002, force_noise=2.0)
    obs, _ = env.reset(seed=0)
    errors = []
    for _ in range(100):
        obs, _, _, _, info = env.step(np.zeros(env.action_space.shape, np.float32))
        r = env.contact_reading
        errors.append(obs["force"] - r.force[: env.n_force])
        measured_normal = obs["force"][env.normal_axis] * env.normal_sign
        assert obs["normal_force"][0] == measured_normal
        assert info["contact_force"] == r.normal_force  # the metrics read the true force
    assert np.std(errors) == pytest.approx(2.0, rel=0.15) and abs(np.mean(errors)) < 0.5
    env.close()


def test_hysteresis_sign_and_low_pass_noise_gain():
    from contactgym.controllers.impedance import SignHysteresis
    from contactgym.sim import LowPass

    s = SignHysteresis(1.0)
    assert [s.update(u) for u in (0.5, 1.5, 0.2, -0.9, -1.1, 0.9, 1.0001)] == [
        0.0,
        1.0,
        1.0,
        1.0,
        -1.0,
        -1.0,
        1.0,
    ]
    f = LowPass(5e-5, 2000.0)
    y = [f.update(u) for u in np.random.default_rng(0).normal(0.0, 1.0, 40000)]
    assert np.std(y[100:]) == pytest.approx(f.noise_gain, rel=0.05)
    assert LowPass(1e-5, 100.0).update(3.0) == 3.0  # starts at its first sample


def test_baselines_read_only_the_nominal_conditions():
    """The hardware addition is sized from the nominal (rated) noise, never from the episode's
    drawn or overridden values, and the nominal wall does not enter the baselines at all."""
    import dataclasses

    from contactgym.envs.schema import Params

    env = ImpactEnv(duration=0.002, conditions="hardware")
    obs, _ = env.reset(seed=0, options={"velocity_noise": 0.05, "force_noise": 3.0})
    assert env.conditions.velocity_noise == 0.05 and env.nominal_conditions.velocity_noise == 0.01
    policy = make_mass_switching(env)
    policy.reset(seed=0)
    assert policy.stop.threshold == pytest.approx(3 * 0.01)
    assert policy.sensing.v_std == pytest.approx(0.01 / np.sqrt(3))
    assert policy.sensing.F_std == 0.5
    actions = [policy(obs)]
    # the same policy with another nominal wall in its context: the same actions
    other = make_mass_switching(env)
    other.reset(seed=0)
    wall = {"K_e": 3e3, "B_e": 0.5, "v0": 1.0, "x_e": 0.05}
    ctx = other.context
    other.context = dataclasses.replace(ctx, conditions=Params({**ctx.conditions.asdict(), **wall}))
    other._reset(other.context)
    np.testing.assert_array_equal(actions[0], other(obs))
    assert make_fixed(env).gains["sensing"] == 1.0  # fixed has no switching: no sensing
    fixed = make_fixed(env)
    fixed.reset(seed=0)
    assert fixed.sensing is None
    ideal = ImpactEnv(duration=0.002)
    ideal.reset(seed=0)
    p = make_mass_switching(ideal)
    p.reset(seed=0)
    assert p.sensing is None and p.stop.threshold == 0.0
    env.close()
    ideal.close()


def test_hardware_bars_short():
    """Short version of the hardware bars (docs/conditions/impact.md): on randomised walls,
    mass_switching never peaks above fixed, settles, and nothing passes the plausibility
    bound; the paper's raw law chatters where the hardware one switches a few times."""
    kw = {"duration": 0.12, "physics": FAST}
    for seed in (0, 4):
        res = {}
        for bl in ("fixed", "mass_switching"):
            env = gym.make(IMPACT, conditions="hardware", **kw)
            res[bl] = run(env, bl, seed=seed, options={"randomize": True})[0]
            env.close()
            assert not res[bl]["implausible_force"] and not res[bl]["unstable"]
        sw = res["mass_switching"]
        assert sw["peak_force_N"] <= res["fixed"]["peak_force_N"]
        assert np.isfinite(sw["settling_time_ms"]) and sw["switches"] < 20
    env = gym.make(IMPACT, conditions="hardware", **kw)
    raw = run(env, "mass_switching_no_stop", seed=0, options={"randomize": True}, sensing=0.0)
    assert raw[0]["switches"] > 100
    env.close()
    env = gym.make(ARM, conditions="hardware", duration=0.01)
    for bl in ("fixed", "mass_switching"):
        res[bl] = run(env, bl, seed=0, options={"randomize": True})[0]
        assert not res[bl]["implausible_force"]
    assert res["mass_switching"]["peak_force_N"] <= res["fixed"]["peak_force_N"]
    env.close()


def test_hardware_and_robustness_cases_contract():
    from contactgym.envs.impact import robustness_cases

    full = [c for c in evaluation_cases() if c.get("conditions") == "hardware"]
    assert {c["baseline"] for c in full} == {"fixed", "mass_switching", "mass_switching_readjust"}
    for c in full:
        assert c["reset_options"] == {"randomize": True}
        assert c["seeds"] == list(range(50 if c["env_id"] == IMPACT else 10))
    quick = [c for c in evaluation_cases(quick=True) if c.get("conditions") == "hardware"]
    assert all(len(c["seeds"]) == (3 if c["env_id"] == IMPACT else 1) for c in quick)
    fig8 = [c for c in evaluation_cases() if c["scenario"].startswith("fig8")]
    assert fig8 and all(c["gains"] == {"sensing": 0.0} for c in fig8)
    names = contactgym.list_baselines(IMPACT)
    for c in robustness_cases():
        assert c["baseline"] in names and c["seeds"] == [0] and c["metric"] == "peak_force_N"
        assert set(c) >= {"scenario", "env_kwargs", "reset_options", "metric_label"}
        gym.make(c["env_id"], **c["env_kwargs"], force_noise=2.0).close()
