"""SurfaceTracking-v0 and its baselines (thesis ch. 3 and 5)."""

from __future__ import annotations

import dataclasses
import math

import gymnasium as gym
import numpy as np
import pytest
from gymnasium.utils.env_checker import check_env

import contactgym
from contactgym import make_baseline
from contactgym.controllers.base import torque_to_action
from contactgym.controllers.surface_adaptive import gain_bounded, spectral_norm_2x2
from contactgym.controllers.surface_pid import local_desired
from contactgym.envs.conditions import condition_table_md
from contactgym.envs.schema import ControllerContext, field_table
from contactgym.envs.surface_tracking import (
    SurfaceTrackingContext,
    SurfaceTrackingEnv,
    evaluation_cases,
    random_surface_distribution,
    robustness_cases,
    scenario_task,
)
from contactgym.models.arms import PlanarA465Model
from contactgym.models.constraints import Circle, Plane, surface_regressor
from contactgym.models.local_surface import LocalSurfaceEstimator, SurfaceEstimate
from contactgym.models.projections import projections, rank1_projections
from contactgym.models.trajectories import quintic, sine_force

ENV_ID = "contactgym/SurfaceTracking-v0"


def make(**kw):
    return gym.make(ENV_ID, **kw)


def run(env, baseline, steps=None, seed=0, options=None, **gains):
    obs, _ = env.reset(seed=seed, options=options or {})
    pol = make_baseline(env, baseline, **gains)
    pol.reset(seed=seed)
    obs_log, info = [obs], {}
    k = 0
    while steps is None or k < steps:
        obs, _, term, trunc, info = env.step(pol(obs))
        obs_log.append(obs)
        k += 1
        if term or trunc:
            break
    return pol, obs_log, info


# ----------------------------------------------------------------------- API


def test_registered_and_baselines_listed():
    assert ENV_ID in contactgym.env_ids()
    assert contactgym.list_baselines(ENV_ID) == ["pid_local", "adaptive"]


def test_check_env_unwrapped_and_made():
    env = make()
    check_env(env.unwrapped, skip_render_check=True)
    env.close()
    check_env(SurfaceTrackingEnv(), skip_render_check=True)


@pytest.mark.parametrize(
    "options",
    [
        {"scenario": "plane90"},
        {"bogus": 1},
        {"scenario": "plane80", "surface": {"kind": "plane", "point": [0.48, 0.2], "angle_deg": 0}},
        {"surface": "plane"},
        {"surface": {"kind": "sphere", "center": [0.4, 0, 0], "radius": 0.2}},
        {"surface": {"kind": "plane", "point": [0.48, 0.2]}},
        {"surface": {"kind": "plane", "point": [0.48], "angle_deg": 10}},
        {"surface": {"kind": "plane", "point": [0.48, 0.2], "angle_deg": float("nan")}},
        {"surface": {"kind": "plane", "point": [0.48, 0.2], "angle_deg": 90}},
        {"surface": {"kind": "plane", "point": [2.0, 0.2], "angle_deg": 10}},
        {"surface": {"kind": "plane", "point": [0.48, 0.2], "angle_deg": 10, "colour": 1}},
        {"surface": {"kind": "circle", "center": [0.3, 0.0], "radius": -0.2, "start_deg": 60}},
        {"surface": {"kind": "circle", "center": [0.3, 0.0], "radius": 0.28}},
        {"surface": {"kind": "circle", "center": [0.3, 0.0], "radius": 0.28, "start_deg": "x"}},
    ],
)
def test_malformed_options_raise(options):
    env = make()
    with pytest.raises(ValueError):
        env.reset(seed=0, options=options)


@pytest.mark.parametrize(
    "kwargs",
    [
        {"friction": -0.1},
        {"force_noise": -1.0},
        {"force_noise": {"sigma": 1.0}},  # the dict form of before the conditions schema
        {"force_bias": -1.0},
        {"preload": 3},
        {"conditions": "lab"},
        {"max_separation": 0},
    ],
)
def test_malformed_kwargs_raise(kwargs):
    with pytest.raises(ValueError):
        SurfaceTrackingEnv(**kwargs)


def test_bad_actions_raise():
    env = make()
    env.reset(seed=0)
    with pytest.raises(ValueError):
        env.step(np.array([np.nan, 0, 0]))
    with pytest.raises(ValueError):
        env.step(np.zeros(2))


# --------------------------------------------------------------- information


def test_true_surface_absent_from_observation():
    """Two different circles through the same start point with the same normal there give the
    same first observation: nothing but the known point (and the force) reaches the policy."""
    start = Circle(np.array([0.3, 0.0]), 0.28).point_at(70.0)
    n = np.array([np.cos(np.deg2rad(70)), np.sin(np.deg2rad(70))])
    c2 = start - 0.33 * n
    env = make()
    obs_a, info_a = env.reset(
        seed=0,
        options={
            "surface": {"kind": "circle", "center": [0.3, 0.0], "radius": 0.28, "start_deg": 70}
        },
    )
    obs_b, _ = env.reset(
        seed=0,
        options={
            "surface": {"kind": "circle", "center": list(c2), "radius": 0.33, "start_deg": 70}
        },
    )
    assert set(obs_a) == {"q", "dq", "force", "pose", "progress_ref", "force_ref", "time"}
    for k in obs_a:
        np.testing.assert_allclose(obs_a[k], obs_b[k], atol=1e-6, err_msg=k)
    ctx = env.unwrapped.controller_context()
    values = [getattr(ctx, f.name) for f in dataclasses.fields(ctx)]
    assert not any(isinstance(v, (Circle, Plane)) for v in values)
    assert "surface" not in info_a


# ------------------------------------------------------------------- physics


def test_contact_force_is_the_force_the_robot_feels():
    """Static oracle at reset: the arm held with tau = g - J^T n lambda_d(0) is at rest, so
    J^T f_obs = g(q) - tau and ||f_obs|| = lambda_d(0) = info["contact_force"]."""
    env = make()
    for scenario in ("plane60", "circle"):
        obs, info = env.reset(seed=0, options={"scenario": scenario})
        u = env.unwrapped
        model = PlanarA465Model()
        tau = u.robot.torques
        J = model.jacobian(obs["q"])[:2]
        np.testing.assert_allclose(
            J.T @ obs["force"], model.gravity(obs["q"]) - tau, rtol=2e-3, atol=2e-3
        )
        assert np.linalg.norm(obs["force"]) == pytest.approx(obs["force_ref"][0], rel=1e-3)
        assert info["contact_force"] == pytest.approx(np.linalg.norm(obs["force"]), rel=1e-9)
        np.testing.assert_allclose(obs["dq"], 0.0, atol=1e-3)


def test_friction_option_shows_coulomb_force_when_sliding():
    env = make(friction=0.3)
    _, obs_log, _ = run(env, "pid_local", steps=900, options={"scenario": "plane60"})
    u = env.unwrapped
    n = u.task.surface.normal
    f = obs_log[-1]["force"]
    fn, ft = f @ n, f @ np.array([n[1], -n[0]])
    assert abs(ft) == pytest.approx(0.3 * fn, rel=0.05)  # mu_tip (1) x mu_surface (0.3)


def test_force_noise_option_perturbs_only_the_observation():
    env = make(force_noise=1.0)
    obs, info = env.reset(seed=0, options={"scenario": "plane80"})
    assert abs(np.linalg.norm(obs["force"]) - info["contact_force"]) > 1e-3


# ------------------------------------------------------------ reproducibility


def test_seeded_runs_repeat_bitwise():
    env = make()
    for baseline in ("pid_local", "adaptive"):
        logs = [run(env, baseline, steps=150, seed=3, options={"scenario": "random"})[1]]
        logs.append(run(env, baseline, steps=150, seed=3, options={"scenario": "random"})[1])
        for a, b in zip(*logs, strict=True):
            for k in a:
                assert np.array_equal(a[k], b[k]), k
    a = run(env, "pid_local", steps=1, seed=4, options={"scenario": "random"})[1][0]
    b = run(env, "pid_local", steps=1, seed=5, options={"scenario": "random"})[1][0]
    assert not np.array_equal(a["q"], b["q"])


def test_random_distribution_documented():
    d = random_surface_distribution()
    assert set(d) >= {"kind", "plane", "circle"}
    cases = evaluation_cases(quick=False)
    rnd = [c for c in cases if c["scenario"] == "random"]
    assert {(c["baseline"], c.get("conditions", "ideal"), len(c["seeds"])) for c in rnd} == {
        ("pid_local", "ideal", 20),
        ("adaptive", "ideal", 20),
        ("pid_local", "hardware", 3),
        ("adaptive", "hardware", 3),
    }
    assert all(c["scenario"] != "random" for c in evaluation_cases(quick=True))


# ----------------------------------------------------------------- baselines


def test_numpy_helpers():
    c = Circle(np.array([0.3, 0.1]), 0.28)
    x = c.point_at(60.0)
    W = surface_regressor("circle", x, 0.1)
    np.testing.assert_allclose(W.T @ c.theta, c.grad(x), atol=1e-12)
    assert np.array_equal(W, c.regressor(x))
    est = LocalSurfaceEstimator(2, 0.5, smoothing=0.5)
    est.reset([0.0, 0.0])
    est.update([0.0, 0.0], [0.0, 10.0])
    est.update([0.0, 0.0], [10.0, 0.0])
    np.testing.assert_allclose(est.normal, np.array([1.0, 1.0]) / np.sqrt(2))
    with pytest.raises(ValueError):
        LocalSurfaceEstimator(1, 0.5, smoothing=1.0)


def _old_planar_jacobian_dot(a, q, dq):
    """The array form the scalar PlanarA465Model.jacobian_dot replaced (cumulative sums)."""
    th, w = np.cumsum(q), np.cumsum(dq)
    rx = np.asarray(a) * np.cos(th) * w
    ry = np.asarray(a) * np.sin(th) * w
    return np.array([-np.cumsum(rx[::-1])[::-1], -np.cumsum(ry[::-1])[::-1], np.zeros(3)])


def test_fast_paths_are_bitwise_the_reference_code():
    """The throughput pass's hot-path rewrites give the same floats as the general code."""
    rng = np.random.default_rng(7)
    m = PlanarA465Model()
    for t in np.concatenate([[-1.0, 0.0, 8.0, 9.5], rng.uniform(0.0, 8.0, 300)]):
        assert quintic(float(t), 0.0, 8.0) == tuple(
            float(v) for v in quintic(np.array(t), 0.0, 8.0)
        )
    for _ in range(300):
        j = rng.normal(size=3) * rng.choice([1e-2, 1.0, 30.0])
        Jp, Q = rank1_projections(j)
        Jp_ref, _, Q_ref = projections(j[None, :])
        assert np.array_equal(Jp, Jp_ref[:, 0]) and np.array_equal(Q, Q_ref)
        tau = rng.normal(size=3) * 300.0
        ratio = tau / m.torque_limit
        assert np.array_equal(
            torque_to_action(tau, m.torque_limit), np.clip(ratio, -1.0, 1.0).astype(np.float32)
        )
        q, u = rng.normal(size=3), rng.normal(size=3)
        assert np.array_equal(m.jacobian_dot(q, u), _old_planar_jacobian_dot(m.a, q, u))
        G = rng.normal(size=(2, 2)) * rng.choice([1e-3, 1.0, 100.0])
        np.testing.assert_allclose(spectral_norm_2x2(G), np.linalg.norm(G, 2), rtol=1e-7)
        svd = np.linalg.norm(G, 2)
        for rho in (svd, svd * (1 + 1e-12), svd * (1 - 1e-12), 2 * svd, 0.5 * svd):
            assert gain_bounded(G, rho) == (svd <= rho)


@pytest.mark.parametrize("scenario", ["plane60", "plane80", "circle"])
def test_references_and_observation_are_the_laws(scenario):
    """Task.references against the array quintic (5.7) and the force profile, the observed pose
    against model.fk and the observed references against Task.references."""
    task, m = scenario_task(scenario), PlanarA465Model()
    rng = np.random.default_rng(11)
    for t in np.concatenate(
        [[0.0, task.t_f, task.t_f + 0.5], rng.uniform(0.0, task.duration, 200)]
    ):
        t = float(t)
        s, ds, dds = (float(v) for v in quintic(np.array(t), 0.0, task.t_f))
        d = task.p1 - task.p0
        lam = sine_force(t, task.force_mean, task.force_amp, task.force_omega, task.force_t_end)
        ref = (task.p0 + s * d, ds * d, dds * d, *(float(v) for v in lam))
        assert task.references(t) == ref
        assert (*task.progress_ref(t), *task.force_ref(t)) == ref
    env = make()
    obs, _ = env.reset(seed=0, options={"scenario": scenario})
    space = env.observation_space
    for _ in range(5):
        assert list(obs) == list(space.spaces) and obs in space  # the packed buffer's layout
        assert np.array_equal(obs["pose"], m.fk(obs["q"]))
        t = float(obs["time"][0])
        assert tuple(obs["progress_ref"]) + tuple(obs["force_ref"]) == task.references(t)
        obs, *_ = env.step(env.action_space.sample())


def test_pid_local_law_matches_the_matrix_form():
    """pid_local's (3.6)-(3.7) against the matrix form: Q = I - J^+ J_phi formed and LAPACK's
    solve for q_d'."""
    env = make()
    obs, _ = env.reset(seed=0, options={"scenario": "plane80"})
    pol = make_baseline(env, "pid_local")
    pol.reset(seed=0)
    m, g = pol.model, pol.gains
    checked = 0
    for _ in range(60):
        preload = pol.int_q is None
        int_q = np.zeros(3) if preload else pol.int_q.copy()
        dF, q_d_prev = pol.dF, pol.q_d
        action = pol(obs)
        if not preload:  # the reference (3.6)-(3.7) with the matrix projections
            n, q, dq = pol.estimator.normal, obs["q"], obs["dq"]
            J_phi = n @ m.jacobian(q)[:2]
            _, Q = rank1_projections(J_phi)
            xd, vd = local_desired("x", obs["progress_ref"], pol.estimator.delayed_point, n, 0.3)
            q_d = m.ik(np.array(xd))
            assert np.array_equal(q_d, pol.q_d) and q_d_prev is not None
            dq_d = np.linalg.solve(m.jacobian(q_d), np.array(vd))
            e, de = q - q_d, dq - dq_d
            lam_d = obs["force_ref"][0]
            tau = -Q @ (g["kp"] * e + g["kv"] * de + g["ki"] * int_q) - J_phi * (
                lam_d - g["kF"] * dF
            )
            np.testing.assert_allclose(action, torque_to_action(tau, m.torque_limit), rtol=1e-6)
            checked += 1
        obs, *_ = env.step(action)
    assert checked == 59


@pytest.mark.parametrize("scenario", ["plane80", "circle"])
def test_true_surface_errors_match_the_array_formulas(scenario):
    """Task.errors (the surface's float methods) against the same definitions in numpy: the
    desired point, ||x - x_d||, the tool angle of the normal at the foot point, the wrapped
    orientation error and phi(x)."""
    task = scenario_task(scenario)
    surf = task.surface
    rng = np.random.default_rng(3)
    for _ in range(200):
        x = np.array([*(task.start + rng.normal(size=2) * 0.01), rng.normal()])
        p = float(task.progress_ref(rng.uniform(0.0, task.t_f))[0])
        if task.progress == "x":
            n, x0 = surf.normal, surf.point
            xd = np.array([p, x0[1] - n[0] / n[1] * (p - x0[0])])
            phi_s = n @ (x[:2] - x0)
        else:
            c, R, a = surf.center, surf.radius, np.deg2rad(np.rad2deg(p))
            xd = c + R * np.array([np.cos(a), np.sin(a)])
            d = x[:2] - c
            n = (c + R * d / np.linalg.norm(d) - c) / R  # the normal at the foot point
            phi_s = d @ d / (2 * R) - R / 2
        phi_true = np.arctan2(-n[1], -n[0])
        e_phi = np.angle(np.exp(1j * (x[2] - phi_true)))
        got = task.errors(x, p)
        assert list(got[0]) == xd.tolist()
        np.testing.assert_allclose(
            got[1:], (phi_true, np.linalg.norm(x[:2] - xd), e_phi, phi_s), rtol=1e-13, atol=1e-15
        )


def test_episode_log_has_the_declared_columns():
    env = make()
    _, obs_log, _ = run(env, "adaptive", steps=7, options={"scenario": "circle"})
    log = env.unwrapped.episode_log
    declared = {c.name for c in SurfaceTrackingEnv.log_columns}
    assert declared | {"theta_true", "theta_hat", "t_theta", "param_err"} == set(log)
    assert log["t"].shape == (8,) and log["t"][0] == 0.0  # the reset state and 7 steps
    assert log["x"].shape == (8, 3) and log["tau"].shape == (8, 3) and log["x_des"].shape == (8, 2)
    assert log["in_contact"].dtype == bool and log["n_points"].dtype.kind == "i"
    assert np.array_equal(log["x"][-1], obs_log[-1]["pose"])
    assert log["theta_hat"].shape == (7, 2) and np.array_equal(log["t_theta"], log["t"][:7])
    env.reset(seed=0)
    assert len(env.unwrapped.episode_log["t"]) == 1  # cleared at reset


def test_reward_terms_sum_to_the_reward_and_weights_scale_them():
    terms = []
    for weights in ({}, {"position_weight": 2.0, "force_weight": 0.0}):
        env = make(**weights)
        env.reset(seed=0, options={"scenario": "plane60"})
        _, r, *_, info = env.step(np.zeros(3, dtype=np.float32))
        assert list(info["reward_terms"]) == ["position", "orientation", "force", "contact"]
        assert r == sum(info["reward_terms"].values())
        terms.append(info["reward_terms"])
    base, scaled = terms
    assert scaled["position"] == 2.0 * base["position"] and scaled["force"] == 0.0
    assert scaled["orientation"] == base["orientation"] and base["force"] < 0.0
    env = make(contact_weight=3.0)
    obs, _ = env.reset(seed=0, options={"scenario": "plane80"})
    u = env.unwrapped
    for _ in range(10):  # pull the tip off the plane: the contact term is the weight
        q = obs["q"]
        tau = u.model.gravity(q) + u.model.jacobian(q)[:2].T @ (60 * u.task.surface.normal)
        obs, _, _, _, info = env.step(np.clip(tau / u.model.torque_limit, -1, 1))
    assert not info["in_contact"] and info["reward_terms"]["contact"] == -3.0


def test_declarations_and_docstring_agree():
    doc = SurfaceTrackingEnv.__doc__
    assert field_table(SurfaceTrackingEnv.observation_fields) in doc
    assert condition_table_md(SurfaceTrackingEnv.condition_table) in doc
    for c in SurfaceTrackingEnv.condition_table:
        assert f"``{c.name}``" in doc and c.source, c.name
    for p in (*SurfaceTrackingEnv.params, *SurfaceTrackingEnv.reset_options):
        assert f"``{p.name}``" in doc, p.name
    env = make()
    env.reset(seed=0)
    ctx = env.unwrapped.controller_context()
    assert isinstance(ctx, SurfaceTrackingContext) and isinstance(ctx, ControllerContext)
    with pytest.raises(dataclasses.FrozenInstanceError):
        ctx.delay_steps = 2
    assert env.unwrapped.params.max_separation == 0.05
    with pytest.raises(ValueError, match=r"argument 'friction' must be a number in \[0, 3\]"):
        SurfaceTrackingEnv(friction=-1.0)
    with pytest.raises(ValueError, match="reset option 'surface' must be .* vertical"):
        env.reset(options={"surface": {"kind": "plane", "point": [0.48, 0.2], "angle_deg": 90}})
    with pytest.raises(ValueError, match="'scenario' and 'surface' exclude each other"):
        env.reset(
            options={
                "scenario": "plane80",
                "surface": {"kind": "plane", "point": [0.48, 0.2], "angle_deg": 0},
            }
        )
    with pytest.raises(ValueError, match="reset option 'scenario' must be one of"):
        env.reset(options={"scenario": "plane90"})


def test_surface_estimate_is_the_local_estimator():
    """The teleoperation laws' SurfaceEstimate is the same estimator, ``mag`` its magnitude."""
    rng = np.random.default_rng(5)
    a, b = LocalSurfaceEstimator(2, 0.5), SurfaceEstimate(2, 0.5)
    a.reset(np.zeros(3))
    b.reset(np.zeros(3))
    for _ in range(20):
        x, f = rng.normal(size=3), rng.normal(size=3) * rng.choice([0.1, 10.0])
        na, ca = a.update(x, f)
        nb, cb = b.update(x, f)
        assert ca == cb and b.mag == a.force_magnitude == math.sqrt(f @ f)
        assert (na is None and nb is None) or np.array_equal(na, nb)
        assert np.array_equal(a.delayed_point, b.delayed_point)


def test_adaptive_estimate_converges_to_a_surface_other_than_its_guess():
    env = make()
    for scenario in ("plane80", "circle"):
        pol, _, _ = run(env, "adaptive", steps=340, options={"scenario": scenario})
        true = env.unwrapped.task.surface.theta
        guess = pol.context.initial_estimate
        assert np.linalg.norm(guess - true) / np.linalg.norm(true) > 0.1
        assert np.linalg.norm(pol.estimate - true) / np.linalg.norm(true) < 0.01


#: main's evaluation figures of the ideal profile before the conditions schema (the ideal regime
#: must stay as it was; rel 1e-9 leaves room for another CPU's last bits only)
IDEAL_FIGURES = {
    "plane60": {
        "pos_err_max_mm": 0.026314706324696683,
        "pos_err_final_mm": 0.020007502250662307,
        "force_err_final_N": 0.00224925598856629,
        "force_err_max_N": 0.18650264484193002,
        "force_overshoot_pct": 0.14669412101420226,
    },
    "plane80": {
        "pos_err_max_mm": 0.020621280605082497,
        "pos_err_final_mm": 0.013433919804271171,
        "force_err_final_N": 4.179109438950945e-06,
        "force_err_max_N": 1.0308673894191287,
        "force_overshoot_pct": 0.6386803952438462,
        "param_conv_time_s": 0.006,
    },
}


def test_plane60_pid_local_meets_the_bar():
    env = make()
    _, _, info = run(env, "pid_local", options={"scenario": "plane60"})
    m = info["episode_metrics"]
    for k, v in IDEAL_FIGURES["plane60"].items():  # the ideal regime is unchanged
        assert m[k] == pytest.approx(v, rel=1e-9), k
    assert m["pos_err_max_mm"] < 1.5 and m["force_err_final_N"] < 5.0
    assert m["force_overshoot_pct"] < 66.0 and m["contact_losses"] == 0 and m["success"]
    log = env.unwrapped.episode_log
    after = log["t"] > 0.5
    assert np.max(np.abs(log["lam"] - log["lam_d"])[after]) < 5.0
    assert {"t", "pos_err", "lam", "lam_d"} <= set(log)


def test_plane80_adaptive_meets_the_bar():
    env = make()
    _, _, info = run(env, "adaptive", options={"scenario": "plane80"})
    m = info["episode_metrics"]
    for k, v in IDEAL_FIGURES["plane80"].items():  # the ideal regime is unchanged
        assert m[k] == pytest.approx(v, rel=1e-9), k
    assert m["param_conv_time_s"] < 3.0 and m["pos_err_final_mm"] < 1.0
    assert m["orient_err_final_deg"] < 0.5 and m["force_err_final_N"] < 1.0
    assert m["force_overshoot_pct"] < 46.0 and m["contact_losses"] == 0


@pytest.mark.parametrize("baseline", ["pid_local", "adaptive"])
def test_recovers_a_lost_contact(baseline):
    """Pull the tip 1 mm off the plane: the free-motion law brings it back to the surface."""
    env = make()
    obs, _ = env.reset(seed=0, options={"scenario": "plane80"})
    pol = make_baseline(env, baseline)
    pol.reset(seed=0)
    u = env.unwrapped
    for _ in range(20):
        obs, *_ = env.step(pol(obs))
    for _ in range(10):
        q = obs["q"]
        tau = u.model.gravity(q) + u.model.jacobian(q)[:2].T @ (60 * u.task.surface.normal)
        pol(obs)
        obs, _, _, _, info = env.step(np.clip(tau / u.model.torque_limit, -1, 1))
    assert not info["in_contact"]
    for _ in range(300):
        obs, _, term, _, info = env.step(pol(obs))
        assert not term
    assert info["in_contact"] and info["contact_force"] > 30.0


# ---------------------------------------------------------------- conditions

HARDWARE = {
    "friction": 0.1,
    "force_noise": 0.5,
    "force_bias": 0.5,
    "encoder_resolution": 2 * math.pi / 400000,
    "velocity": "filtered",
    "velocity_cutoff_hz": 50.0,
    "motor_dynamics": True,
    "preload": False,
}


def test_the_ideal_profile_is_the_default_and_draws_nothing():
    env = make()
    u = env.unwrapped
    assert u.params.conditions == "ideal"
    obs, info = env.reset(seed=3, options={"scenario": "plane80"})
    fresh = np.random.default_rng(np.random.SeedSequence(3)).bit_generator.state
    assert u.np_random.bit_generator.state == fresh  # no draw at all (plane80 draws no task)
    assert info["conditions"] == {c.name: c.ideal for c in u.condition_table}
    ctx = u.controller_context()
    assert ctx.conditions is u.nominal_conditions and not ctx.model.motors
    assert info["contact_force"] == pytest.approx(obs["force_ref"][0], rel=1e-3)  # pre-loaded


def test_hardware_sensing_and_start():
    """Encoder counts, the pose the robot computes from them, filtered-difference velocities,
    a held sensor offset, the unloaded start, and the designer's (nominal) view."""
    env = make(conditions="hardware")
    obs, info = env.reset(seed=0, options={"scenario": "plane60"})
    u = env.unwrapped
    assert info["conditions"] == HARDWARE
    res, T = HARDWARE["encoder_resolution"], u.world.settings.control_dt
    counts = obs["q"] / res
    np.testing.assert_allclose(counts, np.round(counts), atol=1e-6)
    assert np.array_equal(obs["pose"], u.model.fk(obs["q"]))
    assert np.array_equal(obs["dq"], np.zeros(3))  # the filter starts at rest
    assert info["contact_force"] < 0.5  # gravity compensation only: no press before t = 0
    a = 1.0 - math.exp(-2.0 * math.pi * 50.0 * T)
    q0 = obs["q"].copy()
    obs, *_ = env.step(u.model.gravity(obs["q"]) / u.torque_limit)
    np.testing.assert_allclose(obs["dq"], a * (obs["q"] - q0) / T, rtol=1e-9, atol=1e-12)
    assert not np.array_equal(u.bias, np.zeros(2))  # drawn once per episode, held
    ctx = u.controller_context()
    assert ctx.conditions is u.nominal_conditions and ctx.model.motors
    assert ctx.conditions.asdict() == HARDWARE


def test_motor_dynamics_in_the_plant():
    """(B.36)-(B.39): the joint damping is d + r^2 (f_m + K_a K_b / R_a) (one physics step of a
    free arm decelerates as -(H + dH)^-1 (D + D_m) q'), and the rotor inertia lies in the links:
    dH = sum_k r^2 J_mk u_k u_k^T, u_k = the joints that turn link k."""
    from contactgym.envs.surface_tracking import _add_motor_dynamics
    from contactgym.models.arms import motor_terms
    from contactgym.sim import PhysicsSettings, Robot, World

    m = PlanarA465Model()
    q0 = m.ik(np.array([0.482, 0.154, np.deg2rad(-30)]))
    world = World(PhysicsSettings(dt=5e-4, steps_per_control=1, gravity=(0.0, 0.0, 0.0)))
    robot = Robot(world, "a465_planar", q0=q0)
    _add_motor_dynamics(robot)
    inertia, damping, _ = motor_terms()
    U = np.triu(np.ones((3, 3)))
    H = m.mass_matrix(q0) + sum(inertia[k] * np.outer(U[:, k], U[:, k]) for k in range(3))
    np.testing.assert_allclose(robot.mass_matrix(q0), H, atol=1e-9)
    assert np.all(np.diag(H) - np.diag(PlanarA465Model(motors=True).mass_matrix(q0)) >= -1e-12)
    dq0 = np.array([0.01, -0.02, 0.03])
    robot.reset_state(q0, dq0)
    world.step(1)
    accel = (robot.state()[1] - dq0) / 5e-4
    D = np.diag(m.p[8:11] + damping)
    np.testing.assert_allclose(accel, -np.linalg.solve(H, D @ dq0), rtol=1e-3)
    world.close()


def test_baselines_read_only_nominal_conditions():
    """The baselines size their additions from the context's nominal conditions: never from the
    episode's drawn values (env.conditions is made unreadable), and with the ideal conditions
    they keep their default gains; explicit gains win over the hardware tuning."""

    class Unreadable:
        def __getattr__(self, name):
            raise AssertionError(f"a baseline read env.conditions.{name}")

    for baseline in ("pid_local", "adaptive"):
        env = make()
        obs, _ = env.reset(seed=0, options={"scenario": "plane80"})
        pol = make_baseline(env, baseline)
        pol.reset(seed=0)
        assert {k: np.asarray(v).tolist() for k, v in pol.gains.items()} == {
            k: np.asarray(v).tolist() for k, v in pol.default_gains.items()
        }
        env = make(conditions="hardware", randomize=True)
        obs, _ = env.reset(seed=1, options={"scenario": "plane80"})
        u = env.unwrapped
        assert u.conditions.friction != u.nominal_conditions.friction  # drawn vs rated
        u.conditions = Unreadable()
        pol = make_baseline(env, baseline, min_force=2.0)
        pol.reset(seed=0)
        tuned = pol.hardware_gains(pol.context)
        assert tuned and pol.gains["min_force"] == 2.0  # explicit gains win
        for name, value in tuned.items():
            if name != "min_force":
                assert np.array_equal(pol.gains[name], value), name
        for _ in range(20):
            obs, *_ = env.step(pol(obs))


@pytest.mark.parametrize(
    "scenario, baseline, seconds",
    [("plane60", "pid_local", 3.0), ("plane80", "adaptive", 4.0), ("circle", "adaptive", 2.0)],
)
def test_hardware_bars_short(scenario, baseline, seconds):
    """The first seconds of the hardware cases (docs/conditions/surface_tracking.md has the full
    runs and their bars): the contact is built up from rest and never lost, no force is
    implausible; plane60 stays within 1.5 mm; plane80's estimate converges and its errors settle
    below 2 mm / 2 N."""
    env = make(conditions="hardware")
    T = scenario_task(scenario).control_dt
    pol, _, info = run(env, baseline, steps=round(seconds / T), options={"scenario": scenario})
    u = env.unwrapped
    log = u.episode_log
    m = u._episode_metrics(info["unstable"])
    assert not info["unstable"] and not u._implausible
    assert m["contact_losses"] == 0 and bool(log["in_contact"][1:].all())
    late = log["t"] > seconds - 0.5
    if scenario == "plane60":
        assert m["pos_err_max_mm"] <= 1.5
        assert np.max(np.abs(log["lam"] - log["lam_d"])[log["t"] > 1.0]) < 5.0
    if scenario == "plane80":
        assert m["param_conv_time_s"] < 3.5
        assert np.max(log["pos_err"][late]) < 2e-3
        assert np.max(np.abs(log["lam"] - log["lam_d"])[late]) < 2.0


def test_conditions_page_shows_the_declared_profile():
    from pathlib import Path

    page = Path(__file__).resolve().parents[1] / "docs" / "conditions" / "surface_tracking.md"
    assert condition_table_md(SurfaceTrackingEnv.condition_table) in page.read_text()


def test_evaluation_and_robustness_cases():
    full, quick = evaluation_cases(quick=False), evaluation_cases(quick=True)
    for cases, seeds in ((full, [0, 1, 2]), (quick, [0])):
        hw = [c for c in cases if c.get("conditions") == "hardware" and c["scenario"] != "random"]
        assert {(c["scenario"], c["baseline"]) for c in hw} == {
            ("plane60", "pid_local"),
            ("plane80", "adaptive"),
            ("circle", "adaptive"),
        }
        assert all(c["seeds"] == seeds and "conditions" not in c["env_kwargs"] for c in hw)
        nopre = [c for c in cases if c["scenario"].endswith("_nopreload")]
        assert len(nopre) == 3 and all(
            c["env_kwargs"] == {"preload": False} and c["seeds"] == [0] for c in nopre
        )
    assert quick[1]["scenario"] == "plane80" and "conditions" not in quick[1]
    rob = robustness_cases()
    assert [(c["scenario"], c["baseline"]) for c in rob] == [
        ("plane60", "pid_local"),
        ("plane80", "adaptive"),
    ]
    env = make()
    env.reset(seed=0)
    for c in rob:
        assert c["metric"] in env.unwrapped._episode_metrics(False) and c["metric_label"]


def test_report_plot(tmp_path):
    from contactgym.reports.surface import plot

    env = make()
    case = evaluation_cases(quick=True)[1]  # plane80 / adaptive, 0.3 s of it
    run(env, case["baseline"], steps=100, options=case["reset_options"])
    u = env.unwrapped
    metrics = u._episode_metrics(False)
    paths = plot([(case, 0, metrics, u.episode_log)], tmp_path)
    assert paths and all(p.endswith(".png") for p in paths)
