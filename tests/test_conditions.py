"""The conditions schema (contactgym.envs.conditions) through the base env, on the example."""

import math

import gymnasium as gym
import numpy as np
import pytest

import contactgym
from contactgym.envs.base import ContactEnv
from contactgym.envs.conditions import CATALOGUE, Condition, Range, condition_table_md
from contactgym.envs.schema import Param
from contactgym.registration import HARDWARE_IDS, MAX_EPISODE_STEPS
from contactgym.sim import FilteredDifference, quantise
from examples.push_env import PushEnv


def conditions_of(env, seed, options=None):
    _, info = env.reset(seed=seed, options=options)
    assert info["conditions"] == env.unwrapped.conditions.asdict()
    return info["conditions"]


def test_the_ideal_profile_is_the_default_and_the_task_draws_do_not_depend_on_it():
    env = PushEnv()
    assert env.params.conditions == "ideal" and env.params.randomize is False
    assert conditions_of(env, 3) == {"force_noise": 0.0, "friction": 0.0}
    hardware = PushEnv(conditions="hardware", randomize=True)
    # the same task draws (the start's joint perturbation) under both profiles: paired seeds
    obs = [e.reset(seed=3)[0]["q"] for e in (env, hardware)]
    assert np.array_equal(*obs)


def test_hardware_draws_its_ranges_per_episode_seeded_and_bitwise_repeatable():
    env = PushEnv(conditions="hardware")
    first = [conditions_of(env, s)["friction"] for s in range(5)]
    again = [conditions_of(env, s)["friction"] for s in range(5)]
    assert first == again and len(set(first)) == 5
    assert all(0.05 <= f <= 0.15 for f in first)
    assert conditions_of(env, 0)["force_noise"] == 0.5
    # unseeded resets continue the generator: new draws
    assert len({conditions_of(env, None)["friction"] for _ in range(3)}) == 3


def test_explicit_arguments_and_reset_options_override_single_conditions():
    env = PushEnv(conditions="hardware", friction=0.2)
    assert conditions_of(env, 0) == {"force_noise": 0.5, "friction": 0.2}
    assert env.nominal_conditions.friction == 0.2
    assert conditions_of(env, 0, {"friction": 0.3, "force_noise": 0.0}) == {
        "force_noise": 0.0,
        "friction": 0.3,
    }
    assert conditions_of(env, 0)["friction"] == 0.2  # an option holds for its episode only
    made = gym.make("contactgym_examples/Push-v0", conditions="hardware", force_noise=2.0)
    assert conditions_of(made, 0)["force_noise"] == 2.0


def test_randomize_draws_every_randomised_condition_argument_or_option():
    env = PushEnv(randomize=True)
    drawn = [conditions_of(env, s) for s in range(4)]
    assert len({d["force_noise"] for d in drawn}) == 4
    assert all(0 <= d["force_noise"] <= 1 and 0 <= d["friction"] <= 0.3 for d in drawn)
    assert drawn == [conditions_of(env, s) for s in range(4)]
    ideal = PushEnv()
    assert conditions_of(ideal, 0, {"randomize": True}) == drawn[0]
    assert conditions_of(ideal, 0) == {"force_noise": 0.0, "friction": 0.0}
    # an explicit value is never drawn over
    assert conditions_of(PushEnv(randomize=True, friction=0.0), 1)["friction"] == 0.0


def test_baselines_see_the_nominal_conditions_never_the_drawn_ones():
    env = PushEnv(conditions="hardware")
    drawn = conditions_of(env, 7)
    context = env.controller_context()
    assert context.conditions is env.nominal_conditions
    assert context.conditions.friction == pytest.approx(0.1)  # the range's middle
    assert drawn["friction"] != context.conditions.friction
    assert PushEnv(randomize=True).nominal_conditions.force_noise == 0.5


def test_the_episode_reports_its_conditions():
    env = gym.make("contactgym_examples/Push-v0", conditions="hardware")
    drawn = conditions_of(env, 1)
    policy = contactgym.make_baseline(env, "push")
    obs, _ = env.reset(seed=1)
    policy.reset()
    done = False
    while not done:
        obs, _, terminated, truncated, info = env.step(policy(obs))
        done = terminated or truncated
    assert info["episode_params"]["conditions"] == drawn
    assert not info["episode_metrics"]["unstable"]
    assert abs(info["episode_metrics"]["force_final_N"] - 20.0) < 3.0  # 0.5 N noise, mu ~0.1


def test_one_validator_for_conditions():
    with pytest.raises(ValueError, match=r"argument 'friction' must be a number in \[0, 3\]"):
        PushEnv(friction=-1.0)
    with pytest.raises(ValueError, match="argument 'conditions' must be one of 'ideal', 'hard"):
        PushEnv(conditions="real")
    with pytest.raises(ValueError, match="argument 'randomize' must be a bool"):
        PushEnv(randomize=1)
    env = PushEnv()
    with pytest.raises(ValueError, match=r"reset option 'force_noise' must be a number"):
        env.reset(seed=0, options={"force_noise": math.nan})
    with pytest.raises(ValueError, match="unknown reset options"):
        env.reset(seed=0, options={"force_nosie": 1.0})


def test_declarations_are_checked():
    with pytest.raises(ValueError, match="not in the catalogue"):
        Condition("stiffness", 1.0, 2.0)
    with pytest.raises(ValueError, match="hardware condition 'friction' must be"):
        Condition("friction", 0.0, 5.0)
    with pytest.raises(ValueError, match="low <= high"):
        Range(1.0, 0.0)
    with pytest.raises(ValueError, match="outside"):
        Range(0.8, 1.2, nominal=7.0)
    with pytest.raises(ValueError, match="the ideal profile draws nothing"):
        Condition("friction", Range(0.0, 0.1), 0.1)
    with pytest.raises(ValueError, match="only a float condition takes a Range"):
        Condition("motor_dynamics", False, Range(0.0, 1.0))
    assert type(Condition("friction", 0, 1).hardware) is float  # stored normalised
    twice = Condition("friction", 0.0, 0.1)
    with pytest.raises(TypeError, match="names a condition twice"):
        type("Twice", (ContactEnv,), {"condition_table": (twice, twice)})
    own = Condition("box_mass", 0.3, Range(0.2, 0.4), param=Param("box_mass", 0.3, low=0.0))
    assert own.nominal("hardware") == pytest.approx(0.3)
    assert Range(1e4, 1e6, log=True).middle() == pytest.approx(1e5)
    with pytest.raises(TypeError, match="which its condition_table adds"):
        type(
            "Clash",
            (ContactEnv,),
            {"params": (Param("box_mass", 0.3),), "condition_table": (own,)},
        )
    table = condition_table_md(PushEnv.condition_table)
    assert "| ``friction`` | - | 0 | drawn in [0.05, 0.15] | [0, 0.3] |" in table
    assert set(CATALOGUE) >= {"friction", "force_noise", "encoder_resolution", "velocity"}


def test_every_env_has_a_hardware_id():
    for hw, env_id in HARDWARE_IDS.items():
        assert hw == env_id.replace("-v0", "Hardware-v0") and hw in contactgym.env_ids()
        spec = gym.spec(hw)
        assert spec.kwargs == {"conditions": "hardware"}
        assert spec.max_episode_steps == MAX_EPISODE_STEPS[env_id]
        assert spec.max_episode_steps == gym.spec(env_id).max_episode_steps


def test_encoder_kernels():
    assert quantise([0.26, -0.34, 0.0], 0.1) == pytest.approx([0.3, -0.3, 0.0])
    assert quantise([0.25, 0.75], 0.5) == [0.0, 1.0]  # round half to even
    assert quantise([0.123], 0.0) == [0.123]
    assert math.isnan(quantise([math.nan], 0.1)[0])
    d = FilteredDifference(1e-3, 50.0)
    assert d.reset([0.0, 1.0]) == [0.0, 0.0]
    a = 1 - math.exp(-2 * math.pi * 50.0 * 1e-3)
    assert d.update([1e-3, 1.0]) == pytest.approx([a * 1.0, 0.0])
    for k in range(2, 400):  # a ramp of 1 m/s: the estimate converges to 1
        v = d.update([k * 1e-3, 1.0])
    assert v == pytest.approx([1.0, 0.0], abs=1e-9)
    with pytest.raises(ValueError):
        FilteredDifference(1e-3, 0.0)
    with pytest.raises(ValueError, match="exactly one"):
        FilteredDifference(1e-3)
    rng = np.random.default_rng(0)
    assert Range(2.0, 2.0).draw(rng) == 2.0


def test_filtered_difference_time_constant_on_arrays_and_retuned():
    """Given a time constant tau, a = T / (T + tau) (the backward-Euler form the cooperative
    numdiff law uses); on float64 arrays the filter gives the list form's values bitwise, and
    ``tune`` changes the cut-off without touching the state."""
    T, tau = 0.009, 0.02
    p = np.random.default_rng(1).normal(size=(50, 3)).cumsum(axis=0)
    on_lists, on_arrays = (FilteredDifference(T, time_constant=tau) for _ in range(2))
    assert on_lists.alpha == T / (T + tau)
    on_lists.reset(p[0].tolist())
    assert on_arrays.reset(p[0]).tolist() == [0.0, 0.0, 0.0]
    for k in range(1, 50):
        if k == 25:
            for f in (on_lists, on_arrays):
                f.tune(time_constant=0.0)  # the plain backward difference from here
                assert f.alpha == 1.0
        assert on_arrays.update(p[k]).tolist() == on_lists.update(p[k].tolist())
    assert on_lists.velocity == pytest.approx(((p[49] - p[48]) / T).tolist(), rel=1e-12)
    with pytest.raises(ValueError, match="time_constant"):
        FilteredDifference(T, time_constant=-1.0)


# ------------------------------------------------------------------ every registered env
ENV_IDS = contactgym.env_ids(hardware=False)


@pytest.mark.parametrize("env_id", ENV_IDS)
def test_every_env_declares_its_conditions_with_sources(env_id):
    cls = contactgym._env_class(env_id)
    assert cls.condition_table, f"{env_id} declares no conditions"
    for c in cls.condition_table:
        assert c.source, f"{env_id}: condition {c.name!r} gives no source for its hardware value"
    doc = cls.__doc__
    missing = [c.name for c in cls.condition_table if f"``{c.name}``" not in doc]
    assert "Conditions" in doc and not missing, f"{env_id}: the manual misses {missing}"
    hw = env_id.replace("-v0", "Hardware-v0")
    assert HARDWARE_IDS[hw] == env_id


@pytest.mark.parametrize("env_id", ENV_IDS)
def test_hardware_conditions_are_seeded_and_the_baselines_see_only_nominal_ones(env_id):
    hw = env_id.replace("-v0", "Hardware-v0")
    env = gym.make(hw)
    base = env.unwrapped
    obs0, info0 = env.reset(seed=11)
    obs1, info1 = env.reset(seed=11)
    assert info0["conditions"] == info1["conditions"]
    assert all(np.array_equal(obs0[k], obs1[k]) for k in obs0)
    context = base.controller_context()
    assert context.conditions is base.nominal_conditions
    assert base.params.conditions == "hardware"
    env.close()
    randomized = gym.make(env_id, randomize=True)
    draws = [randomized.reset(seed=s)[1]["conditions"] for s in (0, 1)]
    ranged = [c.name for c in base.condition_table if c.randomize is not None]
    assert ranged, f"{env_id}: randomize draws nothing"
    assert any(draws[0][n] != draws[1][n] for n in ranged)
    randomized.close()
