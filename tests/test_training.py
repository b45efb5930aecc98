"""The training and evaluation scripts end to end, with runs a few hundred steps long."""

import inspect
import json
import os
import re
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
import yaml

pytest.importorskip("stable_baselines3")
from stable_baselines3 import DQN, PPO, SAC  # noqa: E402

import contactgym  # noqa: E402
from baselines import evaluate, train  # noqa: E402

REPO = Path(__file__).resolve().parents[1]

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
    checkpoints = sorted((out / "checkpoints").glob("*.zip"))
    assert checkpoints
    # every checkpoint and the final model come with the VecNormalize statistics they need
    normalized = train.load_hyperparams(algo, result["env"], {}).get("normalize") or (
        '"normalize": true' in " ".join(args)
    )
    stats = sorted((out / "checkpoints").glob("*_vecnormalize_*_steps.pkl"))
    assert [re.findall(r"_(\d+)_steps", f.name) for f in stats] == (
        [re.findall(r"_(\d+)_steps", f.name) for f in checkpoints] if normalized else []
    )
    assert (out / "vecnormalize.pkl").exists() == bool(normalized)
    # environment parameters (Impact's wall) are reported apart, not as metrics
    assert len(result["episode_params"]) == 1
    if result["env"] == "contactgym/Impact-v0":
        assert set(result["episode_params"][0]) == {"K_e", "B_e", "v0", "x_e", "ff", "conditions"}
        for metrics in (result["agent"], *result["analytic"].values()):
            assert "peak_force_N" in metrics and not {"K_e", "B_e", "v0"} & set(metrics)


def test_run_from_a_dict_matches_the_command(tmp_path):
    config = {
        "env": "contactgym/CartesianRegulation-v0",
        "algo": "ppo",
        "env_kwargs": {"duration": 0.05},
        "hyperparams": {"n_steps": 64, "batch_size": 32, "n_epochs": 1},
        "timesteps": 64,
        "eval_episodes": 1,
        "progress": "none",
        "out": str(tmp_path / "dict"),
    }
    result = train.run(config)
    # the record as written (eval.json spells non-finite numbers as strings)
    assert evaluate.jsonable(result) == json.loads((tmp_path / "dict" / "eval.json").read_text())
    assert result["timesteps"] == 64 and result["analytic"]["pd"]
    argv = ["--env", config["env"], "--algo", "ppo", "--timesteps", "64", "--eval-episodes", "1"]
    argv += ["--env-kwargs", '{"duration": 0.05}', "--no-progress", "--out", str(tmp_path / "cli")]
    argv += ["--hyperparams", json.dumps(config["hyperparams"])]
    assert train.main(argv) == 0
    twin = json.loads((tmp_path / "cli" / "eval.json").read_text())
    assert twin["agent"] == evaluate.jsonable(result["agent"])
    assert twin["analytic"] == evaluate.jsonable(result["analytic"])


@pytest.mark.parametrize(
    "config, message",
    [
        ({"algo": "ppo"}, "config needs \\['env'\\]"),
        ({"env": "contactgym/Nope-v0", "algo": "ppo"}, "unknown env"),
        ({"env": "contactgym/Impact-v0", "algo": "a2c"}, "unknown algo"),
        (
            {"env": "contactgym/Impact-v0", "algo": "dqn", "steps": 5},
            "unknown options \\['steps'\\]",
        ),
        ({"env": "contactgym/Impact-v0", "algo": "dqn", "env_kwargs": "[1]"}, "JSON dict"),
        ({"env": "contactgym/Impact-v0", "algo": "dqn", "timesteps": 0}, "--timesteps"),
        ({"env": "contactgym/Impact-v0", "algo": "dqn", "progress": "loud"}, "progress"),
    ],
)
def test_run_config_errors_are_precise(config, message):
    with pytest.raises(ValueError, match=message):
        train.config_args(config)


def test_training_outside_a_terminal_prints_progress_of_both_phases(tmp_path):
    """stdout piped (a log): plain progress lines for training and for the final evaluation."""
    cmd = [sys.executable, "-m", "baselines.train", "--env", "contactgym/Impact-v0"]
    cmd += ["--wrapper", "impedance", "--algo", "dqn", "--timesteps", "300", "--seed", "1"]
    cmd += ["--env-kwargs", '{"duration": 0.002}', "--eval-episodes", "1", "--out", "run"]
    cmd += ["--hyperparams", '{"learning_starts": 50, ' + TINY + "}"]
    env = {**os.environ, "PYTHONPATH": str(REPO)}
    proc = subprocess.run(
        cmd, cwd=tmp_path, env=env, capture_output=True, text=True, timeout=120, check=True
    )
    out = proc.stdout
    train_lines = re.findall(
        r"^\[train\] (\d+)/300 steps \((\d+)%\), elapsed .*, ETA .*$", out, re.M
    )
    assert len(train_lines) >= 5 and train_lines[-1] == ("300", "100")
    assert re.search(r"^\[train\] .*episode reward -?[\d.]+ \(mean of last \d+\)$", out, re.M)
    eval_lines = re.findall(r"^\[evaluate\] ([\d.]+)/3 episodes \((\d+)%\), elapsed", out, re.M)
    assert len(eval_lines) >= 5 and eval_lines[-1] == ("3", "100")
    for who in ("agent", "fixed", "mass_switching"):
        assert re.search(rf"^\[evaluate\] .*, {who}, seed 10000$", out, re.M)
    # the comparison table lists metrics, not the wall's parameters
    table = out[out.index("metric ") :]
    assert "peak_force_N" in table and not re.search(r"^(K_e|B_e|v0) ", table, re.M)
    assert (tmp_path / "run" / "eval.json").exists()
    assert "Warning" not in proc.stderr


def test_hyperparameter_files_follow_rl_zoo_format():
    """Every entry holds rl-zoo3's keys and the algorithm's keyword arguments only (rl-zoo3
    passes the rest to the algorithm), and an env_wrapper in a form both tools read."""
    for algo, cls in zip(train.ALGOS, (PPO, SAC, DQN), strict=True):
        params = train.load_hyperparams(algo, "contactgym/does-not-exist-v0")
        assert params["policy"] == "MultiInputPolicy" and params["n_timesteps"] > 0
        assert isinstance(params["policy_kwargs"], dict)
        table = yaml.safe_load((train.HYPERPARAMS / f"{algo}.yml").read_text())
        accepted = set(inspect.signature(cls).parameters) | set(train.ZOO_KEYS)
        for env_id, entry in table.items():
            assert env_id == "default" or env_id in contactgym.env_ids()
            assert set(entry) <= accepted, (algo, env_id, set(entry) - accepted)
            wrapper, kwargs = train.file_wrapper(entry.get("env_wrapper"))
            assert wrapper in ("none", "gains", "impedance")
            if wrapper == "gains":
                assert kwargs["baseline"] in contactgym.list_baselines(env_id)
            if isinstance(entry.get("normalize"), str):
                assert set(train.parse_dict_call(entry["normalize"])) <= {"norm_obs", "norm_reward"}


@pytest.mark.parametrize(
    "entry, expected",
    [
        (None, ("none", {})),
        ("contactgym.wrappers.ImpedanceSwitch", ("impedance", {})),
        (
            [{"contactgym.wrappers.GainSchedule": {"baseline": "pid_local"}}],
            ("gains", {"baseline": "pid_local"}),
        ),
    ],
)
def test_env_wrapper_entries_in_rl_zoo_forms(entry, expected):
    assert train.file_wrapper(entry) == expected


@pytest.mark.parametrize("entry", ["gymnasium.wrappers.TimeLimit", ["a.B", "c.D"]])
def test_env_wrapper_entries_we_cannot_apply_are_refused(entry):
    with pytest.raises(ValueError, match="env_wrapper"):
        train.file_wrapper(entry)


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
        assert set(r) == {
            "env",
            "scenario",
            "baseline",
            "conditions",
            "seed",
            "metrics",
            "paper",
            "wall_s",
        }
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


def test_tensorboard_logs_are_written(tmp_path):
    """``--tensorboard`` works on an install with the rl extra (tensorboard is part of it)."""
    pytest.importorskip("tensorboard")
    argv = ["--env", "contactgym/CartesianRegulation-v0", "--algo", "ppo", "--timesteps", "64"]
    argv += ["--env-kwargs", '{"duration": 0.05}', "--eval-episodes", "1", "--no-progress"]
    argv += ["--hyperparams", '{"n_steps": 64, "batch_size": 32, "n_epochs": 1}']
    argv += ["--tensorboard", "--out", str(tmp_path)]
    assert train.main(argv) == 0
    events = list((tmp_path / "tb").rglob("events.out.tfevents.*"))
    assert events and all(f.stat().st_size > 0 for f in events)


@pytest.mark.slow
def test_rl_report_trains_scores_and_resumes(tmp_path, monkeypatch):
    """rl_report on a smoke scale: the seed trains, is scored by evaluate --policy on its own
    held-out episodes (the agent's metrics equal those training printed) beside its analytic
    baselines and the random policy, and --resume reuses both without training again."""
    from baselines import rl_report

    argv = ["--experiment", "impact_switching", "--seeds", "0", "--out", str(tmp_path)]
    argv += ["--timesteps-scale", "0.01", "--eval-episodes", "2"]
    assert rl_report.main(argv) == 0
    run = tmp_path / "impact_switching" / "seed0"
    trained = json.loads((run / "eval.json").read_text())
    summary = json.loads((tmp_path / "impact_switching.json").read_text())
    rows = summary["rows"]
    assert set(rows) == {"learned", "fixed", "mass_switching", "random"}
    assert rows["learned"][0]["peak_force_N"] == pytest.approx(
        trained["agent"]["peak_force_N"], rel=1e-12
    )
    assert summary["normalized_score"][0]["metric"] == "peak_force_N"
    md = (tmp_path / "rl_results.md").read_text()
    assert "## impact_switching" in md and "| random |" in md and "Normalised score" in md

    def no_training(argv):
        raise AssertionError("--resume trained again")

    monkeypatch.setattr(rl_report.train, "main", no_training)
    assert rl_report.main([*argv, "--resume"]) == 0
