"""Scoring an agent on the benchmark: ``evaluate --policy``, ``score_policy`` and the normalised
score (0 = the random policy, 100 = the best analytic baseline)."""

import json
import math
import shutil

import pytest

from baselines import evaluate

IMPACT = "contactgym/Impact-v0"


def law_37(obs):
    """Paper 003's switching decision from the observation: M_min while x' x'' < 0."""
    return 0 if obs["velocity"][0] * obs["acceleration"][0] < 0 else 1


def test_score_policy_runs_a_callable_beside_the_baselines_and_the_random_policy():
    records = evaluate.score_policy(
        law_37,
        IMPACT,
        "impedance",
        name="law37",
        scenarios=["fig7c: switching"],
        conditions=["ideal"],
    )
    assert [r["baseline"] for r in records] == ["mass_switching", "policy:random", "policy:law37"]
    analytic, random, agent = records
    for r in records:  # the baselines' record fields, the same episode
        assert {k: r[k] for k in ("env", "scenario", "conditions", "seed")} == {
            k: analytic[k] for k in ("env", "scenario", "conditions", "seed")
        }
    # law (37) in the agent's hands is the analytic baseline: score 100
    assert agent["metrics"]["peak_force_N"] == pytest.approx(analytic["metrics"]["peak_force_N"])
    score = agent["normalized_score"]
    assert score["metric"] == "peak_force_N" and score["best_baseline"] == "mass_switching"
    assert score["score"] == pytest.approx(100.0) and score["env_mean"] == pytest.approx(100.0)
    assert score["random"] == pytest.approx(random["metrics"]["peak_force_N"])
    assert agent["trained_on"] == IMPACT and "normalized_score" not in analytic
    table = evaluate.markdown_table(records)
    rows = [line.split(" | ")[1] for line in table.splitlines() if line.startswith("| fig7c")]
    assert rows == ["mass_switching", "policy:random", "policy:law37"]  # agent under analytic
    assert "policy:law37: trained on contactgym/Impact-v0 (ideal regime)" in table


def test_the_random_policy_is_seeded_per_episode():
    kwargs = dict(scenarios=["fig7c: switching"], conditions=["ideal"], baselines=[])
    a = evaluate.score_policy(law_37, IMPACT, "impedance", **kwargs)
    b = evaluate.score_policy(law_37, IMPACT, "impedance", **kwargs)
    assert [r["baseline"] for r in a] == ["policy:random", "policy:agent"]
    assert repr(a[0]["metrics"]) == repr(b[0]["metrics"])  # repr: NaN entries compare equal


def test_the_agent_acts_only_where_its_wrapper_and_spaces_fit():
    with pytest.raises(ValueError, match="wrapper 'gains' needs baseline"):
        evaluate.score_policy(law_37, IMPACT, "gains")
    with pytest.raises(ValueError, match="unknown wrapper"):
        evaluate.score_policy(law_37, IMPACT, "torque")
    with pytest.raises(ValueError, match="name 'random'"):
        evaluate.score_policy(law_37, IMPACT, "impedance", name="random")
    # an impedance agent has no case on a surface env
    records = evaluate.score_policy(
        law_37,
        "contactgym/SurfaceTracking-v0",
        "impedance",
        scenarios=["plane60"],
        conditions=["ideal"],
        baselines=[],
    )
    assert records == []


def _record(baseline, value, scenario="s", **extra):
    return {
        "env": IMPACT,
        "scenario": scenario,
        "baseline": baseline,
        "conditions": "ideal",
        "seed": 0,
        "metrics": {"peak_force_N": value, **extra},
    }


@pytest.mark.parametrize(
    "agent, random, best, expected",
    [
        (150.0, 300.0, 100.0, 75.0),
        (100.0, 300.0, 100.0, 100.0),
        (300.0, 300.0, 100.0, 0.0),
        (500.0, 300.0, 100.0, -100.0),
        (50.0, 300.0, 100.0, 125.0),
        (math.inf, 300.0, 100.0, -math.inf),
        (math.nan, 300.0, 100.0, -math.inf),
        (150.0, math.inf, 100.0, None),
        (150.0, 300.0, math.inf, None),
        (150.0, 100.0, 100.0, None),
    ],
)
def test_normalised_score_and_non_finite_values(agent, random, best, expected):
    records = [_record("fixed", best), _record("policy:random", random), _record("policy:a", agent)]
    [case] = evaluate.normalized_scores(records)["policy:a"][IMPACT]["cases"]
    if expected is None:
        assert case["score"] is None and case["note"]
    else:
        assert case["score"] == pytest.approx(expected)


def test_normalised_score_per_case_and_env_mean():
    records = [
        _record("fixed", 200.0, "a"),
        _record("mass_switching", 100.0, "a"),
        _record("policy:random", 300.0, "a"),
        _record("policy:x", 150.0, "a"),
        _record("policy:x", 250.0, "a") | {"seed": 1},
        _record("fixed", 100.0, "b"),
        _record("policy:random", 200.0, "b"),
        _record("policy:x", 10.0, "b", unstable=True),  # a blow-up counts as inf
        _record("fixed", math.inf, "c"),
        _record("policy:random", 200.0, "c"),
        _record("policy:x", 10.0, "c"),
    ]
    env = evaluate.normalized_scores(records)["policy:x"][IMPACT]
    scores = {c["scenario"]: c["score"] for c in env["cases"]}
    assert scores["a"] == pytest.approx(50.0)  # mean over seeds 200, best of both baselines
    assert scores["b"] == -math.inf and scores["c"] is None
    assert env["cases_scored"] == 2 and env["mean"] == -math.inf
    assert "| policy:x | contactgym/Impact-v0 | **mean** (2/3 cases)" in evaluate.score_table(
        {"policy:x": {IMPACT: env}}
    )


def test_every_env_declares_a_primary_metric():
    import contactgym

    for env_id in contactgym.env_ids():
        assert evaluate.primary_metric(env_id)
    assert evaluate.primary_metric("contactgym/CartesianRegulation-v0") == "final_err_mm"


# ------------------------------------------------- a model trained by baselines.train, scored
pytest.importorskip("stable_baselines3")


@pytest.fixture(scope="module")
def run(tmp_path_factory):
    from baselines import train

    out = tmp_path_factory.mktemp("policy") / "dqn_run"
    argv = ["--env", IMPACT, "--wrapper", "impedance", "--algo", "dqn", "--timesteps", "200"]
    argv += ["--env-kwargs", '{"duration": 0.005}', "--wrapper-kwargs", '{"decision_period": 5}']
    argv += [
        "--hyperparams",
        '{"learning_starts": 50, "normalize": true, "policy_kwargs": "dict(net_arch=[16])"}',
    ]
    argv += ["--eval-episodes", "2", "--seed", "3", "--out", str(out), "--no-progress"]
    assert train.main(argv) == 0
    return out


def test_evaluate_policy_reproduces_the_score_training_printed(run, tmp_path):
    from baselines import train

    trained = json.loads((run / "eval.json").read_text())
    assert trained["eval_seeds"] == [10000, 10001]
    out = tmp_path / "ev"
    argv = ["--policy", str(run / "model.zip"), "--scenario", "training", "--out", str(out)]
    assert evaluate.main(argv + ["--no-plots"]) == 0
    records = evaluate.from_jsonable(json.loads((out / "results.json").read_text()))
    mine = [r for r in records if r["baseline"] == "policy:dqn_run"]
    assert [r["seed"] for r in mine] == trained["eval_seeds"]
    assert all(r["conditions"] == "ideal" and r["env"] == IMPACT for r in mine)
    assert evaluate.jsonable([r["metrics"] for r in mine]) == trained["agent_episodes"]
    # the analytic baselines training compared with, on the same seeds, and their scores
    for name, summary in trained["analytic"].items():
        theirs = [r["metrics"] for r in records if r["baseline"] == name]
        assert len(theirs) == 2
        params = {"K_e", "B_e", "v0", "x_e", "ff", "conditions"}
        assert evaluate.jsonable(train.summarise(theirs, params)) == summary
    assert (
        evaluate.jsonable(train.summarise([r["metrics"] for r in mine], params))
        == (trained["agent"])
    )
    score = mine[0]["normalized_score"]
    assert score["metric"] == "peak_force_N" and score["best_baseline"] == "mass_switching"
    assert math.isfinite(score["score"])
    text = (out / "results.md").read_text()
    assert "| training | policy:dqn_run | ideal | 2 |" in text and "Normalised scores" in text


def test_a_checkpoint_or_a_bare_zip_brings_its_statistics_and_config(run, tmp_path):
    [checkpoint] = [p for p in (run / "checkpoints").glob("dqn_*_steps.zip")][-1:]
    agent = evaluate.load_agent(checkpoint)
    assert agent["name"] == "dqn_run" and agent["wrapper"] == "impedance"
    assert agent["vecnormalize"].endswith(
        checkpoint.stem.replace("dqn_", "dqn_vecnormalize_") + ".pkl"
    )
    assert agent["wrapper_kwargs"] == {"decision_period": 5} and agent["run"]["seeds"] == [
        10000,
        10001,
    ]
    bare = tmp_path / "elsewhere.zip"
    shutil.copy(run / "model.zip", bare)
    with pytest.raises(ValueError, match="give --algo"):
        evaluate.load_agent(bare)
    agent = evaluate.load_agent(bare, "dqn", "impedance", {"decision_period": 5}, name="bare")
    assert agent["trained_on"] is None and agent["vecnormalize"] is None and agent["name"] == "bare"


@pytest.mark.parametrize(
    "argv, message",
    [
        (["--algo", "ppo"], "--algo ppo contradicts"),
        (["--wrapper", "gains"], "--wrapper gains contradicts"),
        (["--env", "contactgym/SurfaceTracking-v0"], "trained on contactgym/Impact-v0"),
        (["--name", "random"], "name 'random'"),
        (["--wrapper-kwargs", "[1]"], "JSON dict"),
        (["--robustness"], "not on --robustness"),
    ],
)
def test_policy_options_that_contradict_the_run_are_errors(run, argv, message, capsys):
    with pytest.raises(SystemExit):
        evaluate.parse_args(["--policy", str(run / "model.zip"), *argv])
    assert message in capsys.readouterr().err


def test_agent_options_need_a_policy(capsys):
    with pytest.raises(SystemExit):
        evaluate.parse_args(["--algo", "dqn"])
    assert "--algo describes an agent: it needs --policy" in capsys.readouterr().err
    with pytest.raises(SystemExit):
        evaluate.parse_args(["--policy", "nowhere.zip", "--algo", "dqn", "--env", IMPACT])
    assert "no model file" in capsys.readouterr().err


def test_without_env_the_agent_runs_on_its_own_env_in_both_regimes(run):
    args = evaluate.parse_args(["--policy", str(run / "model.zip")])
    assert args.env == [IMPACT, "contactgym/ImpactHardware-v0"]
    model = evaluate._loaded(args.agent)[0]
    jobs = evaluate.policy_jobs(args, args.agent, (model.observation_space, model.action_space))
    regimes = {evaluate.regime(case) for _, case, _ in jobs}
    assert regimes == {"ideal", "hardware"}
    names = {case["baseline"] for _, case, _ in jobs}
    assert names == {"policy:random", "policy:dqn_run"}
    # one agent row per setting: "randomized: fixed" and "randomized: mass_switching" are the
    # same episodes
    scenarios = [c["scenario"] for _, c, _ in jobs if c["baseline"] == "policy:dqn_run"]
    assert "randomized: fixed" in scenarios and "randomized: mass_switching" not in scenarios
