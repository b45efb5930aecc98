"""baselines.sweep without Ray: the config, the trial settings, and the trials run in-process."""

import json
from pathlib import Path

import pytest

from baselines import sweep, train

SWEEPS = Path(sweep.__file__).resolve().parent / "sweeps"


def write(tmp_path, text: str) -> Path:
    path = tmp_path / "sweep.yml"
    path.write_text(text)
    return path


def test_example_configs_load_with_their_trial_counts():
    impact = sweep.load_config(SWEEPS / "impact_switching.yml")
    assert sweep.count_trials(impact) == 6  # 2 algorithms x 3 seeds
    assert impact["trial"]["env"] == "contactgym/Impact-v0"
    surface = sweep.load_config(SWEEPS / "surface_robustness.yml")
    assert sweep.count_trials(surface) == 18  # 2 baselines x 3 noise levels x 3 frictions
    assert set(sweep.find_spaces(surface["trial"])) == {
        "baseline",
        "env_kwargs.force_noise",
        "env_kwargs.friction",
    }


def test_spaces_nest_and_exponents_read_as_numbers(tmp_path):
    config = sweep.load_config(
        write(
            tmp_path,
            """
metric: peak_force_N
mode: min
num_samples: 3
trial:
  kind: train
  env: contactgym/Impact-v0
  algo: dqn
  seed: {grid: [0, 1]}
  hyperparams: {learning_rate: {loguniform: [1e-4, 1e-3]}, gamma: 0.99}
""",
        )
    )
    spaces = sweep.find_spaces(config["trial"])
    assert spaces == {
        "seed": ("grid", [0, 1]),
        "hyperparams.learning_rate": ("loguniform", [1e-4, 1e-3]),
    }
    assert sweep.count_trials(config) == 6


@pytest.mark.parametrize(
    "text, message",
    [
        ("metric: x\nmode: low\ntrial: {kind: evaluate}", "mode must be min or max"),
        ("metric: x\nmode: min\nseeds: 3\ntrial: {kind: evaluate}", "unknown keys ['seeds']"),
        ("mode: min\ntrial: {kind: evaluate}", "missing 'metric'"),
        ("metric: x\nmode: min\ntrial: {kind: fit}", "trial.kind must be train or evaluate"),
        (
            "metric: x\nmode: min\ntrial: {kind: train, env: contactgym/Impact-v0, timestep: 5}",
            "trial: unknown keys ['timestep'] for kind train",
        ),
        (
            "metric: x\nmode: min\ntrial: {kind: train, env: contactgym/Nope-v0, algo: ppo}",
            "unknown env 'contactgym/Nope-v0'",
        ),
        (
            "metric: x\nmode: min\n"
            "trial: {kind: train, env: contactgym/Impact-v0, algo: {grid: [ppo, a2c]}}",
            "trial.algo must be one of ['ppo', 'sac', 'dqn'], got 'a2c'",
        ),
        (
            "metric: x\nmode: min\ntrial: {kind: train, env: contactgym/Impact-v0, algo: ppo,"
            " hyperparams: {learning_rate: {loguniform: [0, 1]}}}",
            "hyperparams.learning_rate: loguniform needs 0 < low",
        ),
        (
            "metric: x\nmode: min\ntrial: {kind: train, env: contactgym/Impact-v0, algo: ppo,"
            " seed: {grid: []}}",
            "seed: grid needs a non-empty list",
        ),
        (
            "metric: x\nmode: min\ntrial: {kind: evaluate, env: contactgym/Impact-v0,"
            " baseline: fixed, agent: runs/x}",
            "either trial.baseline or trial.agent",
        ),
        (
            "metric: x\nmode: min\n"
            "trial: {kind: evaluate, env: contactgym/Impact-v0, baseline: {grid: [fixed, pd]}}",
            "contactgym/Impact-v0 has no baseline 'pd'",
        ),
        (
            "metric: x\nmode: min\ntrial: {kind: evaluate, env: contactgym/SurfaceTracking-v0,"
            " baseline: adaptive, scenario: plane70}",
            "has no evaluation case 'plane70'",
        ),
        (
            "metric: x\nmode: min\nscheduler: {type: asha}\n"
            "trial: {kind: evaluate, env: contactgym/Impact-v0, baseline: fixed}",
            "a scheduler needs train trials",
        ),
        (
            "metric: x\nmode: min\nscheduler: {type: hyperband}\n"
            "trial: {kind: train, env: contactgym/Impact-v0, algo: dqn}",
            "scheduler.type must be asha or median",
        ),
        (
            "metric: x\nmode: min\ntrial: {kind: train, env: contactgym/SurfaceTracking-v0,"
            " algo: ppo, wrapper: gains}",
            "trial.wrapper gains needs trial.baseline",
        ),
    ],
)
def test_bad_configs_are_refused_with_the_key_named(tmp_path, text, message):
    path = write(tmp_path, text)
    with pytest.raises(sweep.SweepConfigError) as e:
        sweep.load_config(path)
    assert message in str(e.value) and str(path) in str(e.value)


def test_main_reports_a_bad_config_without_starting_ray(tmp_path, capsys):
    path = write(tmp_path, "metric: x\nmode: up\ntrial: {kind: evaluate}")
    assert sweep.main([str(path), "--out", str(tmp_path / "out")]) == 2
    assert "mode must be min or max" in capsys.readouterr().err
    with pytest.raises(SystemExit):
        sweep.parse_args([str(path), "--resume", "--num-samples", "3"])


def test_evaluation_case_takes_the_benchmark_case_and_the_trial_conditions():
    case = sweep.evaluation_case(
        {
            "kind": "evaluate",
            "env": "contactgym/SurfaceTracking-v0",
            "scenario": "random",
            "baseline": "adaptive",
            "env_kwargs": {"friction": 0.1, "force_noise": 0.5},
            "seeds": [3, 4],
        }
    )
    assert case["reset_options"] == {"scenario": "random"}  # the benchmark's case
    assert case["env_kwargs"] == {"friction": 0.1, "force_noise": 0.5}
    assert case["baseline"] == "adaptive" and case["seeds"] == [3, 4]
    plain = sweep.evaluation_case(
        {"kind": "evaluate", "env": "contactgym/Impact-v0", "baseline": "fixed", "seed": 7}
    )
    assert plain["reset_options"] == {} and plain["seeds"] == [7]


#: a train trial of 300 DQN steps on 5 ms Impact-v0 episodes, evaluated every 100 steps
TINY_TRAIN = {
    "kind": "train",
    "env": "contactgym/Impact-v0",
    "algo": "dqn",
    "wrapper": "impedance",
    "wrapper_kwargs": {"decision_period": 10},
    "env_kwargs": {"duration": 0.005},
    "reset_options": {"randomize": True},
    "seed": 0,
    "timesteps": 300,
    "eval_freq": 100,
    "eval_episodes": 1,
    "compare": ["mass_switching"],
    "hyperparams": {
        "learning_starts": 50,
        "buffer_size": 500,
        "policy_kwargs": "dict(net_arch=[8])",
    },
}


def test_train_config_is_what_baselines_train_runs(tmp_path):
    config = {
        **TINY_TRAIN,
        "algo": "ppo",
        "seed": 2,
        "hyperparams": {"gamma": 0.95, "ppo": {"n_steps": 256}, "dqn": {"learning_starts": 9}},
    }
    setup = train.resolve(sweep.train_config(config, tmp_path))
    args = setup.args
    assert (args.env, args.algo, args.seed, setup.timesteps) == (
        "contactgym/Impact-v0",
        "ppo",
        2,
        300,
    )
    assert args.hyperparams == {"gamma": 0.95, "n_steps": 256}  # the DQN-only keys stay out
    assert setup.params["gamma"] == 0.95 and setup.params["n_steps"] == 256
    assert (setup.wrapper, setup.wrapper_kwargs) == ("impedance", {"decision_period": 10})
    assert args.env_kwargs == {"duration": 0.005} and args.reset_options == {"randomize": True}
    assert args.compare == ["mass_switching"] and args.eval_episodes == 1
    assert args.out == str(tmp_path) and args.progress == "none"
    # no wrapper named: none, not the hyperparameter file's (DQN's Impact-v0 entry switches)
    bare = {k: v for k, v in TINY_TRAIN.items() if k not in ("wrapper", "wrapper_kwargs")}
    assert train.load_hyperparams("dqn", "contactgym/Impact-v0")["env_wrapper"]
    assert train.resolve(sweep.train_config(bare, tmp_path)).wrapper == "none"


def test_repeats_without_a_swept_seed_train_with_a_seed_each():
    config = {"metric": "peak_force_N", "mode": "min", "num_samples": 3, "trial": TINY_TRAIN}
    trial, samples = sweep.tune_space({**config, "trial": {**TINY_TRAIN, "seed": 5}})
    assert samples == 1 and trial == {**TINY_TRAIN, "seed": {"grid": [5, 6, 7]}}
    unseeded = {k: v for k, v in TINY_TRAIN.items() if k != "seed"}
    assert sweep.tune_space({**config, "trial": unseeded})[0]["seed"] == {"grid": [0, 1, 2]}
    assert sweep.count_trials(config) == 3  # as many trials as the repeats
    # a swept seed, one sample, or an evaluate trial: as written
    swept = {**TINY_TRAIN, "seed": {"choice": [1, 2]}}
    assert sweep.tune_space({**config, "trial": swept}) == (swept, 3)
    assert sweep.tune_space({**config, "num_samples": 1}) == (TINY_TRAIN, 1)
    baseline = {"kind": "evaluate", "env": "contactgym/Impact-v0", "baseline": "fixed", "seed": 0}
    assert sweep.tune_space({**config, "trial": baseline}) == (baseline, 3)


def test_help_lists_every_config_key(capsys):
    with pytest.raises(SystemExit) as exit_:
        sweep.parse_args(["--help"])
    assert exit_.value.code == 0
    out = capsys.readouterr().out
    listed = " ".join(out[out.index("config keys:") :].split())
    assert "config keys: " + ", ".join(sweep.TOP_KEYS) in listed
    for kind in ("train", "evaluate"):
        assert f"trial keys, kind {kind}: " + ", ".join(sweep.TRIAL_KEYS[kind]) in listed
    assert ", ".join(f"{{{space}: [...]}}" for space in sweep.SPACES) in listed
    # the module docstring, which --help points to, says what each key means
    assert "pydoc baselines.sweep" in listed
    for key in {*sweep.TOP_KEYS, *sweep.TRIAL_KEYS["train"], *sweep.TRIAL_KEYS["evaluate"]}:
        assert f"``{key}``" in sweep.__doc__ or f"{key}:" in sweep.__doc__, key


def test_train_trial_reports_evaluations_while_training_then_the_final_one(tmp_path, monkeypatch):
    pytest.importorskip("stable_baselines3")
    episodes = []  # (seed, env wrapper) of every evaluation episode, in order

    def run_episode(env, act, seed, *args):
        episodes.append((seed, type(env).__name__))
        return real(env, act, seed, *args)

    real = train.run_episode
    monkeypatch.setattr(train, "run_episode", run_episode)
    reports = []
    final = sweep.train_trial(dict(TINY_TRAIN), tmp_path, reports.append)
    assert [r["timesteps"] for r in reports] == [100, 200]  # 300: the final evaluation
    assert final["timesteps"] == 300 and final["analytic"]["mass_switching"]["peak_force_N"] > 0
    # while training: the agent in its wrapper on seeds of their own; then the final
    # evaluation's held-out seeds, for the agent and the analytic baseline (a bare env)
    periodic, held_out = sweep.PERIODIC_EVAL_SEED, train.EVAL_SEED
    assert episodes == [(periodic, "ImpedanceSwitch")] * 2 + [
        (held_out, "ImpedanceSwitch"),
        (held_out, "FixedResetOptions"),
    ]
    # metrics only: the wall's parameters are left out
    for metrics in (*reports, final, final["analytic"]["mass_switching"]):
        assert "peak_force_N" in metrics and not {"K_e", "B_e", "v0"} & set(metrics)
    # the saved agent, re-evaluated apart on the held-out seeds: the final result
    again = sweep.evaluate_trial(
        {
            "kind": "evaluate",
            "env": "contactgym/Impact-v0",
            "agent": str(tmp_path / "train"),
            "env_kwargs": {"duration": 0.005},
            "reset_options": {"randomize": True},
            "seed": held_out,
        },
        tmp_path,
    )
    assert again["peak_force_N"] == pytest.approx(final["peak_force_N"])
    assert not {"K_e", "B_e", "v0"} & set(again)
    assert json.loads((tmp_path / "episodes.json").read_text())[0]["seed"] == held_out
    assert (tmp_path / "train" / "model.zip").exists()


def test_evaluate_trial_averages_the_seeds_of_a_baseline(tmp_path):
    config = {
        "kind": "evaluate",
        "env": "contactgym/Impact-v0",
        "baseline": "fixed",
        "env_kwargs": {"duration": 0.01, "physics": {"dt": 5e-5, "steps_per_control": 1}},
        "reset_options": {"randomize": True},
        "seeds": [0, 1],
    }
    result = sweep.evaluate_trial(config, tmp_path)
    episodes = json.loads((tmp_path / "episodes.json").read_text())
    peaks = [e["metrics"]["peak_force_N"] for e in episodes]
    assert result["episodes"] == 2 and peaks[0] != peaks[1]
    assert result["peak_force_N"] == pytest.approx(sum(peaks) / 2)
    # the walls drawn are environment parameters: in the episodes, not among the metrics
    assert not {"K_e", "B_e", "v0"} & set(result)
    assert episodes[0]["episode_params"]["K_e"] != episodes[1]["episode_params"]["K_e"]


@pytest.mark.parametrize(
    "values, log",
    [
        ([0.03, 2.0, 4300.0], True),  # the robustness grid: blown-up and tracked errors
        ([1.0, 50.0], False),  # under two decades
        ([0.0, 5.0, 900.0], False),  # a zero has no log
        ([-1.0, 5.0, 900.0], False),
        ([0.1, float("inf"), 30.0], True),  # non-finite values are not plotted
        ([], False),
    ],
)
def test_sweep_plot_uses_a_log_axis_only_over_decades_of_positive_values(values, log):
    assert sweep.wants_log_axis(values) is log
