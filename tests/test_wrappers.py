"""Wrappers: check_env, input validation, gains reach the baseline, info is kept."""

import numpy as np
import pytest
from gymnasium.utils.env_checker import check_env

from contactgym.wrappers import FixedResetOptions, GainSchedule
from examples.push_env import PushEnv


def test_gain_schedule_check_env_and_mapping():
    env = GainSchedule(
        PushEnv(duration=0.06), "push", ranges={"force": (5.0, 40.0)}, observe_gains=True
    )
    check_env(env, skip_render_check=True)
    assert env.action_space.shape == (1,)
    assert env.gains_for([-1.0])["force"] == pytest.approx(env.low[0])
    assert env.gains_for([1.0])["force"] == pytest.approx(env.high[0])
    env.close()


def test_gain_schedule_drives_the_baseline():
    env = GainSchedule(PushEnv(duration=0.3), "push", ranges={"force": (5.0, 40.0)})
    obs, _ = env.reset(seed=0)
    for _ in range(150):
        obs, r, term, trunc, info = env.step(np.array([1.0]))  # force = 40 N
    assert info["gains"]["force"] == pytest.approx(40.0)
    assert info["contact_force"] == pytest.approx(40.0, rel=2e-2)
    assert "episode_metrics" in info and "time" in info
    env.close()


@pytest.mark.parametrize("bad", [np.array([np.nan]), np.array([2.0]), np.zeros(2), "x"])
def test_gain_schedule_rejects_bad_actions(bad):
    env = GainSchedule(PushEnv(), "push", ranges={"force": (5.0, 40.0)})
    env.reset(seed=0)
    with pytest.raises(ValueError):
        env.step(bad)
    env.step(np.zeros(1))  # still usable
    env.close()


def test_gain_schedule_rejects_bad_configuration():
    with pytest.raises(ValueError, match="no gain"):
        GainSchedule(PushEnv(), "push", gains=["stiffness"])
    with pytest.raises(ValueError, match="admissible"):
        GainSchedule(PushEnv(), "push", ranges={"force": (1.0, 1e4)})
    with pytest.raises(ValueError, match="log_scale"):
        GainSchedule(PushEnv(), "push", ranges={"force": (0.0, 10.0)}, log_scale=True)
    auto = GainSchedule(PushEnv(), "push", ranges={"force": (0.0, 10.0)})
    assert auto.gains_for([0.0])["force"] == pytest.approx(5.0)  # linear where low = 0
    with pytest.raises(ValueError, match="no baseline"):
        GainSchedule(PushEnv(), "pull")


def test_fixed_reset_options():
    env = FixedResetOptions(PushEnv(), {"force": 33.0})
    env.reset(seed=0)
    assert env.unwrapped.force_ref == 33.0
    env.reset(seed=0, options={"force": 12.0})
    assert env.unwrapped.force_ref == 12.0
    with pytest.raises(ValueError):
        FixedResetOptions(PushEnv(), "force")


# ----------------------------------------------------------------- every env it applies to
import gymnasium as gym  # noqa: E402

import contactgym  # noqa: E402
from contactgym.wrappers import ImpedanceSwitch  # noqa: E402


@pytest.mark.parametrize("env_id", contactgym.env_ids())
def test_gain_schedule_check_env_on_every_env(env_id):
    name = contactgym.list_baselines(env_id)[0]
    env = GainSchedule(gym.make(env_id), name, observe_gains=True)
    check_env(env, skip_render_check=True)
    obs, _ = env.reset(seed=0)
    obs, r, term, trunc, info = env.step(env.action_space.sample())
    assert set(info["gains"]) == set(env.gain_names) and "time" in info
    assert np.all(np.isfinite(obs["gains"]))
    env.close()


@pytest.mark.parametrize("env_id", contactgym.env_ids())
def test_every_baseline_exposes_schedulable_gains(env_id):
    env = gym.make(env_id)
    for name in contactgym.list_baselines(env_id):
        policy = contactgym.make_baseline(env, name)
        assert set(policy.gain_ranges) <= set(policy.default_gains)
        wrapped = GainSchedule(env, name)  # needs at least one gain with a finite range
        assert wrapped.action_space.shape[0] >= 1
    env.close()


@pytest.mark.parametrize("env_id", ["contactgym/Impact-v0", "contactgym/ArmImpact-v0"])
@pytest.mark.parametrize("mode", ["discrete", "continuous"])
def test_impedance_switch_check_env(env_id, mode):
    env = ImpedanceSwitch(gym.make(env_id, duration=0.002), mode=mode, observe_impedance=True)
    check_env(env, skip_render_check=True)
    env.close()


@pytest.mark.parametrize("env_id", ["contactgym/Impact-v0", "contactgym/ArmImpact-v0"])
def test_impedance_switch_driven_by_law_37_reproduces_the_analytic_baseline(env_id):
    """An agent that picks M_min exactly when x' x'' < 0 is the mass_switching baseline."""
    kwargs = {"duration": 0.03}
    env = ImpedanceSwitch(gym.make(env_id, **kwargs))
    obs, _ = env.reset(seed=0)
    axis = 0 if env_id.endswith("/Impact-v0") else 1
    M = 1
    while True:
        prod = obs["velocity"][axis] * obs["acceleration"][axis]
        M = 0 if prod < 0 else (1 if prod > 0 else M)  # (37), hold at 0
        obs, r, term, trunc, info = env.step(M)
        if term or trunc:
            break
    ref_env = gym.make(env_id, **kwargs)
    ref_obs, _ = ref_env.reset(seed=0)
    policy = contactgym.make_baseline(ref_env, "mass_switching", stop_factor=0.0)
    policy.reset(seed=0)
    while True:
        ref_obs, r, term, trunc, ref_info = ref_env.step(policy(ref_obs))
        if term or trunc:
            break
    ours, theirs = info["episode_metrics"], ref_info["episode_metrics"]
    assert ours["peak_force_N"] == pytest.approx(theirs["peak_force_N"], rel=1e-9)
    assert info["switches"] == theirs["switches"]
    assert ours["peak_force_N"] < 250.0  # switching, not the 430 N of a fixed M_d = 10
    env.close()
    ref_env.close()


def test_impedance_switch_validation():
    env = ImpedanceSwitch(gym.make("contactgym/Impact-v0", duration=0.001))
    env.reset(seed=0)
    for bad in (2, -1, 0.5, np.nan, "x", True, [0, 1]):
        with pytest.raises(ValueError):
            env.step(bad)
    env.step(np.int64(1))
    cont = ImpedanceSwitch(gym.make("contactgym/Impact-v0", duration=0.001), mode="continuous")
    cont.reset(seed=0)
    for bad in (np.array([np.nan, 0.0]), np.array([2.0, 0.0]), np.zeros(3)):
        with pytest.raises(ValueError):
            cont.step(bad)
    assert cont.impedance_for(np.array([-1.0, 1.0])) == pytest.approx((0.01, 1e4))
    with pytest.raises(ValueError, match="applies to"):
        ImpedanceSwitch(gym.make("contactgym/SurfaceTracking-v0"))
    with pytest.raises(ValueError):
        ImpedanceSwitch(gym.make("contactgym/Impact-v0"), M_min=-1.0)
    with pytest.raises(ValueError):
        ImpedanceSwitch(gym.make("contactgym/Impact-v0"), decision_period=0)


# ------------------------------------------------------- decision period and change penalty
def _run(env, actions):
    env.reset(seed=0)
    out = []
    for a in actions:
        out.append(env.step(a))
        if out[-1][2] or out[-1][3]:
            break
    return out


def test_impedance_switch_decision_period_sums_the_held_steps():
    kwargs = {"duration": 0.002}  # 200 control steps of 10 us
    fine = ImpedanceSwitch(gym.make("contactgym/Impact-v0", **kwargs))
    coarse = ImpedanceSwitch(gym.make("contactgym/Impact-v0", **kwargs), decision_period=7)
    actions = [1, 0, 0, 1, 0, 1] * 10
    steps = _run(coarse, actions)
    fine_steps = _run(fine, [a for a in actions for _ in range(7)])
    assert len(steps) == -(-200 // 7)  # ceil(N / k) decisions
    assert coarse.unwrapped.episode_step == 200
    for i, (_, reward, _, _, info) in enumerate(steps):
        held = fine_steps[7 * i : 7 * i + 7]
        assert reward == pytest.approx(sum(s[1] for s in held), rel=1e-12, abs=1e-12)
        assert sum(info["reward_terms"].values()) == pytest.approx(reward, rel=1e-12, abs=1e-12)
        assert info["reward_terms"]["change_penalty"] == 0.0
    # the last held step's info: the episode metrics pass through unchanged
    ours, theirs = steps[-1][4]["episode_metrics"], fine_steps[-1][4]["episode_metrics"]
    assert repr(ours) == repr(theirs)  # repr: NaN entries compare equal
    chosen = [1] + actions[: len(steps)]  # the episode starts at M_max
    switches = sum(a != b for a, b in zip(chosen, chosen[1:], strict=False))
    assert steps[-1][4]["switches"] == fine_steps[-1][4]["switches"] == switches
    check_env(coarse, skip_render_check=True)


def test_impedance_switch_change_penalty_per_mass_switch():
    kwargs = {"duration": 0.001}
    plain = _run(ImpedanceSwitch(gym.make("contactgym/Impact-v0", **kwargs)), [1, 0, 0, 1] * 30)
    env = ImpedanceSwitch(gym.make("contactgym/Impact-v0", **kwargs), change_penalty=0.5)
    penalised = _run(env, [1, 0, 0, 1] * 30)
    for i, (a, b) in enumerate(zip(plain, penalised, strict=True)):
        switched = i % 4 in (1, 3)  # 1 -> 0 and 0 -> 1 (the episode starts at M_max)
        assert b[1] == pytest.approx(a[1] - 0.5 * switched, abs=1e-12)
        assert b[4]["reward_terms"]["change_penalty"] == -0.5 * switched
    check_env(env, skip_render_check=True)


@pytest.mark.parametrize(
    "kwargs",
    [
        {"decision_period": 0},
        {"decision_period": 2.5},
        {"decision_period": True},
        {"decision_period": "3"},
        {"change_penalty": -1.0},
        {"change_penalty": np.inf},
        {"change_penalty": np.nan},
        {"change_penalty": "0.1"},
    ],
)
def test_decision_settings_are_validated(kwargs):
    name = next(iter(kwargs))
    with pytest.raises(ValueError, match=name):
        ImpedanceSwitch(gym.make("contactgym/Impact-v0", duration=0.001), **kwargs)
    with pytest.raises(ValueError, match=name):
        GainSchedule(PushEnv(), "push", ranges={"force": (5.0, 40.0)}, **kwargs)


def test_gain_schedule_decision_period_and_l1_change_penalty():
    def make(**kw):
        return GainSchedule(PushEnv(duration=0.12), "push", ranges={"force": (5.0, 40.0)}, **kw)

    actions = [np.array([x]) for x in (0.0, 0.5, 0.5, -1.0, 1.0)] * 3
    plain = _run(make(), [a for a in actions for _ in range(4)])
    held = _run(make(decision_period=4, change_penalty=0.25), actions)
    assert len(held) == len(actions)
    previous = None
    for i, (_, reward, _, _, info) in enumerate(held):
        change = 0.0 if previous is None else abs(actions[i][0] - previous)
        previous = actions[i][0]
        base = sum(s[1] for s in plain[4 * i : 4 * i + 4])
        assert reward == pytest.approx(base - 0.25 * change, abs=1e-9)
        assert info["reward_terms"]["change_penalty"] == pytest.approx(-0.25 * change)
        assert sum(info["reward_terms"].values()) == pytest.approx(reward, abs=1e-9)
        assert info["gains"] == plain[4 * i + 3][4]["gains"]
    env = make(decision_period=3, change_penalty=0.1, observe_gains=True)
    check_env(env, skip_render_check=True)
    env.reset(seed=0)
    env.step(np.array([1.0]))  # a new episode's first decision is free again
    env.reset(seed=1)
    assert env.step(np.array([-1.0]))[4]["reward_terms"]["change_penalty"] == 0.0


def test_gain_schedule_relative_starts_at_the_tuned_baseline_every_episode():
    """relative=True: the zero action is the baseline with the gains it tuned for the episode's
    nominal conditions (pid_local's hardware gains on the hardware profile), bitwise, in every
    episode; an action scales them, an array gain entry by entry."""
    import gymnasium as gym

    import contactgym

    kwargs = {}
    env = GainSchedule(
        gym.make("contactgym/SurfaceTrackingHardware-v0", **kwargs),
        "pid_local",
        gains=["kp", "kv", "kF"],
        ranges={"kp": (0.5, 2.0), "kv": (0.5, 2.0)},
        relative=True,
    )
    check_env(env, skip_render_check=True)
    ref_env = gym.make("contactgym/SurfaceTrackingHardware-v0", **kwargs)
    ref = contactgym.make_baseline(ref_env, "pid_local")
    for seed in (0, 1):  # the second episode starts from the tuned gains again
        obs, _ = env.reset(seed=seed)
        ref_obs, _ = ref_env.reset(seed=seed)
        ref.reset(seed=seed)
        for _ in range(20):
            obs, _, _, _, info = env.step(np.zeros(3, np.float32))
            ref_obs, *_ = ref_env.step(ref(ref_obs))
            assert np.array_equal(obs["q"], ref_obs["q"])
        assert info["gains"]["kp"] == pytest.approx(ref.gains["kp"], rel=1e-12)
    assert ref.gains["kp"] == 5000.0  # the hardware set, not the ideal 1500
    _, _, _, _, info = env.step(np.array([1.0, -1.0, 0.0], np.float32))
    assert info["gains"]["kp"] == pytest.approx(10000.0)
    assert info["gains"]["kv"] == pytest.approx(75.0)
    with pytest.raises(ValueError, match="relative"):
        GainSchedule(ref_env, "pid_local", relative="yes")
    wide = GainSchedule(ref_env, "pid_local", gains=["kv"], relative=True)  # (0.25, 4) x 150
    with pytest.raises(ValueError, match="admissible range"):
        wide.reset(seed=0)
    env.close()
    ref_env.close()
