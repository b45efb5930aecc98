"""The training and evaluation scripts end to end, with runs a few hundred steps long."""

import json

import numpy as np
import pytest
from stable_baselines3 import DQN, PPO, SAC

from baselines import evaluate, train

TINY = '"policy_kwargs": "dict(net_arch=[16])"'


@pytest.mark.parametrize(
    "algo, cls, args",
    [
        (
            "ppo",
            PPO,
            [
                "--env",
                "contactgym/CartesianRegulation-v0",
                "--env-kwargs",
                '{"duration": 0.05}',
                "--hyperparams",
                '{"n_steps": 64, "batch_size": 32, "n_epochs": 1, ' + TINY + "}",
            ],
        ),
        (
            "sac",
            SAC,
            [
                "--env",
                "contactgym/SurfaceTracking-v0",
                "--wrapper",
                "gains",
                "--baseline",
                "pid_local",
                "--reset-options",
                '{"scenario": "random"}',
                "--hyperparams",
                '{"learning_starts": 50, "batch_size": 32, "buffer_size": 1000, ' + TINY + "}",
            ],
        ),
        (
            "dqn",
            DQN,
            [
                "--env",
                "contactgym/Impact-v0",
                "--wrapper",
                "impedance",
                "--env-kwargs",
                '{"duration": 0.002}',
                "--hyperparams",
                '{"learning_starts": 50, "normalize": true, ' + TINY + "}",
            ],
        ),
    ],
)
def test_short_training_run_saves_reloads_and_scores(tmp_path, algo, cls, args):
    out = tmp_path / algo
    steps = 300
    assert (
        train.main(
            args
            + [
                "--algo",
                algo,
                "--timesteps",
                str(steps),
                "--seed",
                "1",
                "--out",
                str(out),
                "--eval-episodes",
                "1",
                "--no-progress",
            ]
        )
        == 0
    )
    model = cls.load(out / "model.zip")
    result = json.loads((out / "eval.json").read_text())
    assert result["algo"] == algo and result["timesteps"] == steps
    assert result["agent"] and result["analytic"]
    for metrics in result["analytic"].values():
        assert set(metrics) <= set(result["agent"]) | {"param_conv_time_s"}
    episodes = sum(len(f.read_text().splitlines()) - 2 for f in out.glob("monitor*.csv"))
    assert (out / "training_curve.png").exists() == (episodes > 0)
    assert model.observation_space is not None and model.action_space is not None
    assert list((out / "checkpoints").glob("*.zip"))


def test_hyperparameter_files_follow_rl_zoo_format():
    for algo in train.ALGOS:
        params = train.load_hyperparams(algo, "contactgym/does-not-exist-v0")
        assert params["policy"] == "MultiInputPolicy" and params["n_timesteps"] > 0
        assert isinstance(params["policy_kwargs"], dict)


def test_evaluate_quick_writes_results_matching_the_schema(tmp_path):
    assert (
        evaluate.main(
            [
                "--env",
                "contactgym/SurfaceTracking-v0",
                "--scenario",
                "plane80",
                "--out",
                str(tmp_path),
            ]
        )
        == 0
    )
    records = json.loads((tmp_path / "results.json").read_text())
    assert records
    for r in records:
        assert set(r) == {"env", "scenario", "baseline", "seed", "metrics", "paper", "wall_s"}
        assert r["env"] == "contactgym/SurfaceTracking-v0" and r["scenario"] == "plane80"
        for key in ("pos_err_final_mm", "force_err_final_N", "contact_losses", "success"):
            assert key in r["metrics"]
    assert "plane80" in (tmp_path / "results.md").read_text()
    assert list(tmp_path.glob("*.png"))
    # a second run with the same seeds gives the same numbers
    again = tmp_path / "again"
    evaluate.main(
        [
            "--env",
            "contactgym/SurfaceTracking-v0",
            "--scenario",
            "plane80",
            "--out",
            str(again),
            "--no-plots",
        ]
    )
    twin = json.loads((again / "results.json").read_text())
    assert [r["metrics"] for r in twin] == [r["metrics"] for r in records]
    assert np.isfinite(records[0]["wall_s"])


def test_evaluate_rejects_unknown_env(tmp_path):
    with pytest.raises(SystemExit):
        evaluate.main(["--env", "contactgym/Nope-v0", "--out", str(tmp_path)])
