"""Wrappers: check_env, input validation, gains reach the baseline, info is kept."""

import numpy as np
import pytest
from gymnasium.utils.env_checker import check_env

from contactgym.wrappers import FixedResetOptions, GainSchedule
from tests.toy_env import ToyPushEnv


def test_gain_schedule_check_env_and_mapping():
    env = GainSchedule(
        ToyPushEnv(episode_steps=30), "push", ranges={"force": (5.0, 40.0)}, observe_gains=True
    )
    check_env(env, skip_render_check=True)
    assert env.action_space.shape == (1,)
    assert env.gains_for([-1.0])["force"] == pytest.approx(env.low[0])
    assert env.gains_for([1.0])["force"] == pytest.approx(env.high[0])
    env.close()


def test_gain_schedule_drives_the_baseline():
    env = GainSchedule(ToyPushEnv(episode_steps=150), "push", ranges={"force": (5.0, 40.0)})
    obs, _ = env.reset(seed=0)
    for _ in range(150):
        obs, r, term, trunc, info = env.step(np.array([1.0]))  # force = 40 N
    assert info["gains"]["force"] == pytest.approx(40.0)
    assert info["contact_force"] == pytest.approx(40.0, rel=2e-2)
    assert "episode_metrics" in info and "time" in info
    env.close()


@pytest.mark.parametrize("bad", [np.array([np.nan]), np.array([2.0]), np.zeros(2), "x"])
def test_gain_schedule_rejects_bad_actions(bad):
    env = GainSchedule(ToyPushEnv(), "push", ranges={"force": (5.0, 40.0)})
    env.reset(seed=0)
    with pytest.raises(ValueError):
        env.step(bad)
    env.step(np.zeros(1))  # still usable
    env.close()


def test_gain_schedule_rejects_bad_configuration():
    with pytest.raises(ValueError, match="no gain"):
        GainSchedule(ToyPushEnv(), "push", gains=["stiffness"])
    with pytest.raises(ValueError, match="admissible"):
        GainSchedule(ToyPushEnv(), "push", ranges={"force": (1.0, 1e4)})
    with pytest.raises(ValueError, match="log_scale"):
        GainSchedule(ToyPushEnv(), "push", ranges={"force": (0.0, 10.0)})
    with pytest.raises(ValueError, match="no baseline"):
        GainSchedule(ToyPushEnv(), "pull")


def test_fixed_reset_options():
    env = FixedResetOptions(ToyPushEnv(), {"force": 33.0})
    env.reset(seed=0)
    assert env.unwrapped.force_ref == 33.0
    env.reset(seed=0, options={"force": 12.0})
    assert env.unwrapped.force_ref == 12.0
    with pytest.raises(ValueError):
        FixedResetOptions(ToyPushEnv(), "force")
