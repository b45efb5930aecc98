"""Sweeps on Ray Tune: seeds, hyperparameter searches and grids of env conditions.

    python -m baselines.sweep CONFIG.yml [--address HOST:PORT] [--num-samples N]
                              [--max-concurrent K] [--resume] [--out DIR]

A trial is either a training run (``kind: train``: ``baselines.train`` followed by its final
evaluation, the agent next to analytic baselines on the same seeds) or an evaluation of one
analytic baseline or trained agent under one set of env conditions (``kind: evaluate``).
CONFIG is YAML (examples in ``baselines/sweeps/``)::

    metric: peak_force_N          # what the trials report that ranks them
    mode: min                     # min | max
    num_samples: 1                # repeats of the grid (see below)
    max_concurrent: 2             # trials at once (default: as many as the CPUs allow)
    columns: [settling_time_ms]   # metrics sweep.md shows next to the metric (sweep.csv: all)
    scheduler:                    # optional, train trials: stop poor trials early
      type: asha                  # asha | median; other keys go to ray.tune's scheduler
      grace_period: 5000          # in timesteps (time_attr "timesteps"; max_t: the timesteps)
    trial:
      kind: train                 # or evaluate
      env: contactgym/Impact-v0
      algo: {grid: [dqn, ppo]}
      ...

Any value under ``trial``, however deeply nested, may be a search space: ``{grid: [...]}``
(every value, crossed with the other grids), ``{choice: [...]}``, ``{uniform: [low, high]}``,
``{loguniform: [low, high]}``, ``{randint: [low, high]}`` (high excluded).

``kind: train`` keys: ``env``, ``algo`` (ppo | sac | dqn), ``wrapper`` (none | gains | impedance,
default none), ``baseline`` (the one ``gains`` drives), ``wrapper_kwargs``, ``env_kwargs``,
``reset_options``, ``hyperparams`` (rl-zoo3 names over ``baselines/hyperparams/<algo>.yml``; a key
named after an algorithm holds that algorithm's own), ``timesteps``, ``seed``, ``eval_episodes``
(default 5), ``eval_freq`` (timesteps between the evaluations reported to Tune while training,
default a quarter of the run), ``compare`` (analytic baselines of the final evaluation). Every
report carries ``timesteps`` and the agent's metrics averaged over ``eval_episodes`` episodes
(environment parameters, such as Impact-v0's ``K_e``, left out); the final one also
``analytic.<baseline>.<metric>``. The final evaluation is ``baselines.train``'s, on its held-out
seeds 10000, 10001, ...; the evaluations while training (what a scheduler stops trials on) run
the same env on seeds of their own, ``PERIODIC_EVAL_SEED`` (20000), 20001, ...

``kind: evaluate`` keys: ``env``, ``baseline`` or ``agent`` (a ``baselines.train`` output
folder), ``scenario`` (a case of the env's ``evaluation_cases``: its reset options, gains, env
kwargs and seeds are the defaults), ``env_kwargs`` (over the case's), ``reset_options``,
``gains``, ``seeds`` (a list) or ``seed``. Reported: the metrics averaged over the seeds (flags:
the fraction set; where a value is not finite, the median), environment parameters left out
(each episode's are in the trial's ``episodes.json``).

``num_samples`` repeats the grid, drawing the random spaces anew each time. Where a train trial's
``seed`` is not a search space, the repeats would train alike: repeat ``i`` trains with seed
``seed + i`` instead (``seed`` defaults to 0), and the tables show the seed as a swept column.
Evaluate trials are deterministic: their repeats differ only through random spaces.

Writes to DIR (default ``runs/sweep/<CONFIG name>``): ``sweep.yml`` (the config), ``trials/``
(Ray Tune's records, a folder per trial with its outputs), ``sweep.csv`` and ``sweep.md`` (one row
per trial: the swept values, the metrics, the wall time), ``sweep.png`` (the metric against each
swept parameter); and prints a line per trial and the best config.

Ray runs on this machine by default (its cores, loopback only, nothing to start);
``--address HOST:PORT`` joins a running cluster instead (every node needs contactgym with the
``rl`` and ``distributed`` extras, and DIR must be a folder every node sees). ``--resume``
continues an interrupted sweep in DIR: finished trials keep their results and are not run again.
Each trial asks Ray for 1 CPU. Needs the ``distributed`` extra (``ray[tune]``).
"""

from __future__ import annotations

import argparse
import csv
import json
import logging
import math
import os
import re
import sys
import textwrap
import time
from pathlib import Path

import yaml

import contactgym
from baselines import evaluate, train
from baselines.evaluate import from_jsonable, jsonable
from baselines.train import ALGOS

SPACES = ("grid", "choice", "uniform", "loguniform", "randint")
TOP_KEYS = ("metric", "mode", "num_samples", "max_concurrent", "columns", "scheduler", "trial")
TRIAL_KEYS = {
    "train": tuple(
        "kind env algo wrapper baseline wrapper_kwargs env_kwargs reset_options hyperparams "
        "timesteps seed eval_episodes eval_freq compare".split()
    ),
    "evaluate": tuple(
        "kind env baseline agent scenario env_kwargs reset_options gains seeds seed".split()
    ),
}
#: a train trial's keys that are ``baselines.train.run`` options of the same name
TRAIN_OPTIONS = tuple(
    "env algo baseline wrapper_kwargs env_kwargs reset_options timesteps seed eval_episodes "
    "compare".split()
)
#: first seed of the evaluations while training (the final one's are train.EVAL_SEED, ...)
PERIODIC_EVAL_SEED = 20_000


class SweepConfigError(ValueError):
    """A sweep config that cannot run; the message names the file and the key."""


class _Loader(yaml.SafeLoader):
    """YAML 1.1 reads 1e-4 as a string; read it as the number everyone means."""


_Loader.add_implicit_resolver(
    "tag:yaml.org,2002:float",
    re.compile(r"^[-+]?(\d+\.?\d*|\.\d+)[eE][-+]?\d+$"),
    list("-+0123456789."),
)


# --- the config -------------------------------------------------------------------------------


def _space(node):
    """``(kind, argument)`` where ``node`` is a search space, else None."""
    if isinstance(node, dict) and len(node) == 1 and next(iter(node)) in SPACES:
        return next(iter(node.items()))
    return None


def find_spaces(node, path: str = "") -> dict[str, tuple[str, list]]:
    """Dotted path -> (kind, argument) of every search space in ``node``, checked."""
    space = _space(node)
    if space is not None:
        kind, arg = space
        if not isinstance(arg, list) or not arg:
            raise SweepConfigError(f"{path}: {kind} needs a non-empty list, got {arg!r}")
        if kind in ("uniform", "loguniform", "randint"):
            if len(arg) != 2 or not all(isinstance(v, (int, float)) for v in arg):
                raise SweepConfigError(f"{path}: {kind} needs [low, high] numbers, got {arg!r}")
            low, high = arg
            if not low < high:
                raise SweepConfigError(f"{path}: {kind} needs low < high, got {arg!r}")
            if kind == "loguniform" and low <= 0:
                raise SweepConfigError(f"{path}: loguniform needs 0 < low, got {arg!r}")
            if kind == "randint" and not all(isinstance(v, int) for v in arg):
                raise SweepConfigError(f"{path}: randint needs integers, got {arg!r}")
        return {path: (kind, arg)}
    found = {}
    if isinstance(node, dict):
        for key, value in node.items():
            found.update(find_spaces(value, f"{path}.{key}" if path else str(key)))
    return found


def to_tune(node):
    """The config with its search spaces as ``ray.tune`` objects."""
    from ray import tune

    space = _space(node)
    if space is not None:
        kind, arg = space
        make = {
            "grid": tune.grid_search,
            "choice": tune.choice,
            "uniform": lambda a: tune.uniform(*a),
            "loguniform": lambda a: tune.loguniform(*a),
            "randint": lambda a: tune.randint(*a),
        }[kind]
        return make(arg)
    if isinstance(node, dict):
        return {k: to_tune(v) for k, v in node.items()}
    return node


def _options(node) -> list:
    """The values a key can take: the grid's or choice's, else the plain value itself."""
    space = _space(node)
    if space is None:
        return [node]
    kind, arg = space
    return list(arg) if kind in ("grid", "choice") else []


def load_config(path: str | Path) -> dict:
    """Read and check a sweep config; raises :class:`SweepConfigError` naming what is wrong."""
    path = Path(path)
    if not path.is_file():
        raise SweepConfigError(f"{path}: no such file")
    try:
        config = yaml.load(path.read_text(), Loader=_Loader)
    except yaml.YAMLError as e:
        raise SweepConfigError(f"{path}: not valid YAML: {e}") from None
    try:
        check_config(config)
    except SweepConfigError as e:
        raise SweepConfigError(f"{path}: {e}") from None
    return config


def check_config(config) -> None:
    if not isinstance(config, dict):
        raise SweepConfigError("expected a mapping with metric, mode and trial")
    unknown = sorted(set(config) - set(TOP_KEYS))
    if unknown:
        raise SweepConfigError(f"unknown keys {unknown}; allowed: {list(TOP_KEYS)}")
    for key in ("metric", "mode", "trial"):
        if key not in config:
            raise SweepConfigError(f"missing {key!r}")
    if not isinstance(config["metric"], str):
        raise SweepConfigError(f"metric must be a metric name, got {config['metric']!r}")
    if config["mode"] not in ("min", "max"):
        raise SweepConfigError(f"mode must be min or max, got {config['mode']!r}")
    for key in ("num_samples", "max_concurrent"):
        value = config.get(key, 1)
        if not (isinstance(value, int) and value >= 1):
            raise SweepConfigError(f"{key} must be an integer >= 1, got {value!r}")
    columns = config.get("columns", [])
    if not (isinstance(columns, list) and all(isinstance(c, str) for c in columns)):
        raise SweepConfigError(f"columns must be a list of metric names, got {columns!r}")
    trial = config["trial"]
    if not isinstance(trial, dict):
        raise SweepConfigError("trial must be a mapping")
    kind = trial.get("kind")
    if kind not in TRIAL_KEYS:
        raise SweepConfigError(f"trial.kind must be train or evaluate, got {kind!r}")
    unknown = sorted(set(trial) - set(TRIAL_KEYS[kind]))
    if unknown:
        raise SweepConfigError(
            f"trial: unknown keys {unknown} for kind {kind}; allowed: {list(TRIAL_KEYS[kind])}"
        )
    find_spaces(trial)
    envs = _options(trial.get("env"))
    for env_id in envs:
        if env_id not in contactgym.env_ids():
            raise SweepConfigError(
                f"trial.env: unknown env {env_id!r}; registered: {contactgym.env_ids()}"
            )
    baselines = [b for b in _options(trial.get("baseline")) if b is not None]
    for env_id in envs:
        known = contactgym.list_baselines(env_id)
        for name in baselines:
            if name not in known:
                raise SweepConfigError(
                    f"trial.baseline: {env_id} has no baseline {name!r}; available: {known}"
                )
    if kind == "train":
        _check_train(trial)
    else:
        _check_evaluate(trial, envs)
    _check_scheduler(config)


def _check_train(trial: dict) -> None:
    for algo in _options(trial.get("algo")):
        if algo not in ALGOS:
            raise SweepConfigError(f"trial.algo must be one of {list(ALGOS)}, got {algo!r}")
    for wrapper in _options(trial.get("wrapper", "none")):
        if wrapper not in ("none", "gains", "impedance"):
            raise SweepConfigError(f"trial.wrapper must be none, gains or impedance: {wrapper!r}")
        if wrapper == "gains" and not trial.get("baseline"):
            raise SweepConfigError("trial.wrapper gains needs trial.baseline (the driven law)")
    for key in ("timesteps", "eval_episodes", "eval_freq"):
        for value in _options(trial.get(key, 1)):
            if not (isinstance(value, int) and value >= 1):
                raise SweepConfigError(f"trial.{key} must be an integer >= 1, got {value!r}")


def _check_evaluate(trial: dict, envs: list) -> None:
    if ("baseline" in trial) == ("agent" in trial):
        raise SweepConfigError("an evaluate trial needs either trial.baseline or trial.agent")
    if "seeds" in trial and "seed" in trial:
        raise SweepConfigError("give trial.seeds (a list) or trial.seed, not both")
    for agent in _options(trial.get("agent")):
        if agent is not None and not Path(agent, "eval.json").is_file():
            raise SweepConfigError(
                f"trial.agent: {agent!r} is not a baselines.train output folder (no eval.json)"
            )
    for name in _options(trial.get("scenario")):
        for env_id in envs:
            if name is not None and not _benchmark_cases(env_id, name):
                known = sorted({c["scenario"] for c in _benchmark_cases(env_id)})
                raise SweepConfigError(
                    f"trial.scenario: {env_id} has no evaluation case {name!r}; cases: {known}"
                )


def _check_scheduler(config: dict) -> None:
    scheduler = config.get("scheduler")
    if scheduler is None:
        return
    if not isinstance(scheduler, dict) or scheduler.get("type") not in ("asha", "median"):
        raise SweepConfigError(f"scheduler.type must be asha or median, got {scheduler!r}")
    if config["trial"]["kind"] != "train":
        raise SweepConfigError("a scheduler needs train trials (they report while training)")
    if scheduler["type"] == "asha" and "max_t" not in scheduler:
        if not isinstance(config["trial"].get("timesteps"), int):
            raise SweepConfigError("scheduler asha needs max_t where trial.timesteps is swept")


def make_scheduler(config: dict):
    """The config's ``ray.tune`` scheduler (None: run every trial to its end)."""
    options = dict(config.get("scheduler") or {})
    if not options:
        return None
    from ray.tune.schedulers import ASHAScheduler, MedianStoppingRule

    kind = options.pop("type")
    options.setdefault("time_attr", "timesteps")
    if kind == "asha":
        options.setdefault("max_t", config["trial"]["timesteps"])
    cls = ASHAScheduler if kind == "asha" else MedianStoppingRule
    try:
        return cls(**options)
    except (TypeError, ValueError) as e:
        raise SweepConfigError(f"scheduler: {e}") from None


def tune_space(config: dict) -> tuple[dict, int]:
    """The trial config Tune samples and its number of samples.

    Repeats (``num_samples`` > 1) of a train trial whose ``seed`` is not a search space become
    a grid over ``seed``, ``seed + 1``, ... (one sample each), so they train differently; random
    spaces are still drawn anew for each.
    """
    trial, samples = config["trial"], config.get("num_samples", 1)
    if trial["kind"] != "train" or samples == 1 or "seed" in find_spaces(trial):
        return trial, samples
    first = trial.get("seed", 0)
    return {**trial, "seed": {"grid": [first + i for i in range(samples)]}}, 1


def count_trials(config: dict) -> int:
    grids = [len(arg) for kind, arg in find_spaces(config["trial"]).values() if kind == "grid"]
    return config.get("num_samples", 1) * math.prod(grids)


# --- the trials (run in Ray workers) -----------------------------------------------------------


def _benchmark_cases(env_id: str, scenario: str | None = None) -> list[dict]:
    """The env's evaluation cases (quick set first, then the full set's)."""
    cases = evaluate.cases_for(env_id, quick=True) + evaluate.cases_for(env_id, quick=False)
    return [c for c in cases if scenario is None or c["scenario"] == scenario]


def evaluation_case(config: dict) -> dict:
    """The episode settings of an evaluate trial: its benchmark case, with the trial's changes."""
    name = config.get("scenario")
    case = {"scenario": name or "custom", "env_kwargs": {}, "reset_options": {}, "seeds": [0]}
    if name is not None:
        cases = _benchmark_cases(config["env"], name)
        same = [c for c in cases if c["baseline"] == config.get("baseline")]
        case = dict((same or cases)[0])
        if not same:  # another baseline's case: its conditions, not its gains
            case.pop("gains", None)
    seeds = config.get("seeds", [config["seed"]] if "seed" in config else case.get("seeds", [0]))
    return {
        **case,
        "baseline": config.get("baseline", "agent"),
        "env_kwargs": {**case.get("env_kwargs", {}), **config.get("env_kwargs", {})},
        "reset_options": {**case.get("reset_options", {}), **config.get("reset_options", {})},
        "gains": {**case.get("gains", {}), **config.get("gains", {})},
        "seeds": [int(s) for s in seeds],
    }


def agent_episodes(agent_dir: str, env_id: str, case: dict, seeds: list[int]) -> list:
    """``(episode_metrics, episode_params)`` of a trained agent (a ``baselines.train`` output
    folder) on a case, one per seed."""
    import stable_baselines3 as sb3

    agent_dir = Path(agent_dir)
    run = from_jsonable(json.loads((agent_dir / "eval.json").read_text()))
    if run["env"] != env_id:
        raise ValueError(f"agent {agent_dir} was trained on {run['env']}, not {env_id}")
    model = getattr(sb3, run["algo"].upper()).load(agent_dir / "model.zip", device="cpu")
    env = train.make_env(
        env_id,
        case["env_kwargs"],
        case["reset_options"],
        run["wrapper"],
        run["baseline"],
        run["wrapper_kwargs"],
    )
    normalize = None
    if (agent_dir / "vecnormalize.pkl").exists():
        from stable_baselines3.common.vec_env import DummyVecEnv, VecNormalize

        stats = VecNormalize.load(str(agent_dir / "vecnormalize.pkl"), DummyVecEnv([lambda: env]))
        normalize = stats.normalize_obs
    try:
        act = train.agent_act(model, normalize)
        return [train.run_episode(env, act, s) for s in seeds]
    finally:
        env.close()


def evaluate_trial(config: dict, trial_dir: Path) -> dict:
    """Episodes of one baseline (or agent) under one set of conditions; their mean metrics."""
    case = evaluation_case(config)
    env_id = config["env"]
    if "agent" in config:
        runs = agent_episodes(config["agent"], env_id, case, case["seeds"])
    else:
        runs = [evaluate.run_episode(env_id, case, s)[:2] for s in case["seeds"]]
    episodes = [
        {"seed": s, "metrics": m, "episode_params": params}
        for s, (m, params) in zip(case["seeds"], runs, strict=True)
    ]
    (trial_dir / "episodes.json").write_text(json.dumps(jsonable(episodes), indent=1))
    return {**train.score(runs), "episodes": len(runs)}


def train_config(config: dict, out: Path) -> dict:
    """The :func:`baselines.train.run` config of a train trial writing to ``out``: its options,
    wrapper none unless it names one, and its ``hyperparams`` with the trial algorithm's own
    keys over the shared ones (the other algorithms' left out)."""
    hyperparams = dict(config.get("hyperparams") or {})
    own = {a: hyperparams.pop(a, None) or {} for a in ALGOS}
    return {
        **{k: config[k] for k in TRAIN_OPTIONS if config.get(k) is not None},
        "wrapper": config.get("wrapper", "none"),
        "hyperparams": {**hyperparams, **own[config["algo"]]},
        "out": str(out),
        "progress": "none",
    }


def periodic_evaluation(setup: train.Setup, eval_freq: int | None, report):
    """An SB3 callback that evaluates the agent every ``eval_freq`` timesteps (None: a quarter
    of the run) and reports its metrics and the timesteps.

    The episodes are those of the run's final evaluation (the env, wrapper and kwargs that
    :func:`baselines.train.resolve` made of the trial) on seeds of their own,
    ``PERIODIC_EVAL_SEED`` + i: what a scheduler selects on is never the final evaluation's
    held-out episodes.
    """
    from stable_baselines3.common.callbacks import BaseCallback

    total = setup.timesteps
    every = eval_freq or max(1, total // 4)
    seeds = [PERIODIC_EVAL_SEED + i for i in range(setup.args.eval_episodes)]

    class PeriodicEvaluation(BaseCallback):
        def __init__(self):
            super().__init__()
            self.next, self.env = every, None

        def _on_step(self) -> bool:
            if self.num_timesteps < self.next:
                return True
            while self.next <= self.num_timesteps:
                self.next += every
            if self.num_timesteps < total:  # the final evaluation comes next
                report({**self.evaluate(), "timesteps": self.num_timesteps})
            return True

        def evaluate(self) -> dict:
            if self.env is None:
                self.env = setup.make_env()
            vec_normalize = self.model.get_vec_normalize_env()
            normalize = vec_normalize.normalize_obs if vec_normalize else None
            act = train.agent_act(self.model, normalize)
            return train.score([train.run_episode(self.env, act, s) for s in seeds])

        def _on_training_end(self) -> None:
            if self.env is not None:
                self.env.close()

    return PeriodicEvaluation()


def train_trial(config: dict, trial_dir: Path, report) -> dict:
    """``baselines.train.run`` with evaluations reported while it trains; its final evaluation."""
    setup = train.resolve(train_config(config, trial_dir / "train"))
    result = train.run(
        setup, callbacks=[periodic_evaluation(setup, config.get("eval_freq"), report)]
    )
    return {
        **result["agent"],
        "analytic": result["analytic"],
        "timesteps": result["timesteps"],
        "train_wall_s": result["train_wall_s"],
    }


def run_trial(config: dict) -> None:
    """The Ray Tune trainable: one trial, reported to Tune, its result kept in its folder.

    A trial that finished before its sweep was interrupted reports its kept result again
    instead of running again (Tune may not have recorded it as finished).
    """
    from ray import tune

    trial_dir = Path(tune.get_context().get_trial_dir())
    kept = trial_dir / "trial_result.json"
    try:
        tune.report(json.loads(kept.read_text()))
        return
    except (FileNotFoundError, json.JSONDecodeError):
        pass  # not finished (or its record was cut short): run it
    start = time.perf_counter()
    if config["kind"] == "train":
        metrics = train_trial(config, trial_dir, tune.report)
    else:
        metrics = evaluate_trial(config, trial_dir)
    metrics = {**metrics, "wall_s": time.perf_counter() - start, "final": True}
    tmp = kept.with_suffix(".tmp")
    tmp.write_text(json.dumps(metrics))
    os.replace(tmp, kept)  # whole or absent, whatever stops the driver
    tune.report(metrics)


# --- the driver --------------------------------------------------------------------------------

#: keys Tune adds to every result (dropped from the tables)
TUNE_KEYS = {
    "timestamp",
    "checkpoint_dir_name",
    "done",
    "training_iteration",
    "trial_id",
    "date",
    "time_this_iter_s",
    "time_total_s",
    "pid",
    "hostname",
    "node_ip",
    "config",
    "time_since_restore",
    "iterations_since_restore",
    "timesteps_since_restore",
    "timesteps_total",
    "episodes_total",
    "experiment_tag",
    "final",
}


def _get(config: dict, path: str):
    for part in path.split("."):
        config = config.get(part) if isinstance(config, dict) else None
    return config


def _flatten(metrics: dict, prefix: str = "") -> dict:
    out = {}
    for k, v in metrics.items():
        if isinstance(v, dict):
            out.update(_flatten(v, f"{prefix}{k}."))
        else:
            out[f"{prefix}{k}"] = v
    return out


def _label(config: dict, swept) -> str:
    return " ".join(f"{p}={evaluate._fmt(_get(config, p))}" for p in swept)


def _progress_callback(metric: str, swept: list[str], config: dict):
    """A Tune callback printing a line per trial start, evaluation, end and failure."""
    from ray.tune import Callback

    total = count_trials(config)

    def finished(trials, trial):
        return 1 + sum(t.status in ("TERMINATED", "ERROR") for t in trials if t is not trial)

    def name(trial):
        return f"trial {trial.trial_id.rpartition('_')[2]}"

    class TrialLines(Callback):
        def on_trial_start(self, iteration, trials, trial, **info):
            print(f"  start  {name(trial)}  {_label(trial.config, swept)}", flush=True)

        def on_trial_result(self, iteration, trials, trial, result, **info):
            if not result.get("final") and "timesteps" in result:
                value = evaluate._fmt(result.get(metric, float("nan")))
                steps = result["timesteps"]
                print(f"         {name(trial)}  {steps} steps: {metric} {value}", flush=True)

        def on_trial_complete(self, iteration, trials, trial, **info):
            result = trial.last_result or {}
            state = "done" if result.get("final") else "stopped early"
            value = evaluate._fmt(result.get(metric, float("nan")))
            wall = result.get("wall_s", result.get("time_total_s", float("nan")))
            print(
                f"[{finished(trials, trial)}/{total}] {state}  {name(trial)}  "
                f"{_label(trial.config, swept)}  {metric} {value}  ({wall:.0f} s)",
                flush=True,
            )

        def on_trial_error(self, iteration, trials, trial, **info):
            written = Path(trial.error_file or "")  # Tune's copy, before it reaches DIR
            lines = written.read_text().strip().splitlines() if written.is_file() else [""]
            print(
                f"[{finished(trials, trial)}/{total}] FAILED  {name(trial)}  "
                f"{_label(trial.config, swept)}: {lines[-1]} "
                f"(traceback: {Path(trial.path) / 'error.txt'})",
                flush=True,
            )

    return TrialLines()


def result_rows(results, metric: str, swept: list[str]) -> list[dict]:
    """One row per trial (trial order): status, swept values, metrics, wall time."""
    rows = []
    for result in results:
        metrics = dict(result.metrics or {})
        trial_id = str(metrics.get("trial_id") or Path(result.path).name)
        status = "error" if result.error else "done" if metrics.get("final") else "stopped early"
        values = _flatten({k: v for k, v in metrics.items() if k not in TUNE_KEYS})
        wall = values.pop("wall_s", metrics.get("time_total_s"))
        row = {"trial": trial_id.rpartition("_")[2], "status": status}
        row.update({p: _get(result.config, p) for p in swept})
        row[metric] = values.pop(metric, None)
        row.update(values)
        row["wall_s"] = wall
        row["_config"] = result.config
        rows.append(row)
    return sorted(rows, key=lambda r: r["trial"])


def best_row(rows: list[dict], metric: str, mode: str) -> dict | None:
    scored = [
        r
        for r in rows
        if r["status"] == "done"
        and isinstance(r[metric], (int, float))
        and math.isfinite(r[metric])
    ]
    if not scored:
        return None
    return (min if mode == "min" else max)(scored, key=lambda r: r[metric])


def write_tables(rows, out: Path, config: dict, swept: list[str], best) -> None:
    columns = list(dict.fromkeys(k for r in rows for k in r if k != "_config"))
    with (out / "sweep.csv").open("w", newline="") as f:
        writer = csv.DictWriter(f, fieldnames=columns)
        writer.writeheader()
        for r in rows:
            writer.writerow({k: jsonable(r.get(k)) for k in columns})
    metric = config["metric"]
    shown = ["trial", "status", *swept, metric]
    shown += [c for c in config.get("columns", []) if c not in shown] + ["wall_s"]
    lines = [
        f"# Sweep {out.name}: {metric} ({config['mode']})\n",
        f"{len(rows)} trials; best: trial {best['trial']} ({_label(best['_config'], swept)}), "
        f"{metric} {evaluate._fmt(best[metric])}.\n"
        if best
        else f"{len(rows)} trials; none finished with a finite {metric}.\n",
        "| " + " | ".join(shown) + " |",
        "|" + "---|" * len(shown),
    ]
    for r in rows:
        cells = ["—" if r.get(c) is None else evaluate._fmt(r[c]) for c in shown]
        lines.append("| " + " | ".join(cells) + " |")
    (out / "sweep.md").write_text("\n".join(lines) + "\n")


def wants_log_axis(values) -> bool:
    """Whether a metric reads better on a log axis: all finite values positive and spanning more
    than two decades (an error that blows up under some conditions and not others)."""
    finite = [v for v in values if math.isfinite(v)]
    return bool(finite) and min(finite) > 0 and max(finite) > 100 * min(finite)


def plot(rows, out: Path, config: dict, spaces: dict) -> Path | None:
    """``sweep.png``: the metric of every finished trial against each swept parameter."""
    metric = config["metric"]
    done = [r for r in rows if r["status"] == "done" and isinstance(r[metric], (int, float))]
    if not done:
        return None
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    params = list(spaces) or ["trial"]
    log_y = wants_log_axis([r[metric] for r in done])
    fig, axes = plt.subplots(1, len(params), figsize=(4 * len(params), 3.4), squeeze=False)
    for ax, param in zip(axes[0], params, strict=True):
        x = [r[param] for r in done]
        y = [r[metric] for r in done]
        if all(isinstance(v, (int, float)) and not isinstance(v, bool) for v in x):
            ax.plot(x, y, "o", alpha=0.7)
            if spaces.get(param, ("",))[0] == "loguniform":
                ax.set_xscale("log")
        else:
            labels = list(dict.fromkeys(str(v) for v in x))
            ax.plot([labels.index(str(v)) for v in x], y, "o", alpha=0.7)
            ax.set_xticks(range(len(labels)), labels, rotation=30 if len(labels) > 3 else 0)
            ax.set_xlim(-0.5, len(labels) - 0.5)
        ax.set_xlabel(param)
        ax.set_ylabel(metric)
        if log_y:
            ax.set_yscale("log")
    fig.suptitle(f"{out.name}: {metric} ({config['mode']}) per trial")
    fig.tight_layout()
    path = out / "sweep.png"
    fig.savefig(path, dpi=110)
    plt.close(fig)
    return path


def _keys_help() -> str:
    """The config keys, for ``--help`` (their meanings: the module docstring)."""
    lines = [
        ("config keys: ", TOP_KEYS),
        ("trial keys, kind train: ", TRIAL_KEYS["train"]),
        ("trial keys, kind evaluate: ", TRIAL_KEYS["evaluate"]),
        ("search spaces (any trial value): ", [f"{{{s}: [...]}}" for s in SPACES]),
    ]
    text = [
        textwrap.fill(head + ", ".join(keys), 88, subsequent_indent="    ") for head, keys in lines
    ]
    return "\n".join(text + ["what each key means: python -m pydoc baselines.sweep"])


def parse_args(argv):
    p = argparse.ArgumentParser(
        description="Run a sweep of training or evaluation trials on Ray Tune "
        "(local by default, or on a running Ray cluster).",
        epilog=_keys_help(),
        formatter_class=argparse.RawDescriptionHelpFormatter,
    )
    p.add_argument("config", help="sweep config (YAML; examples in baselines/sweeps/)")
    p.add_argument("--address", default=None, help="HOST:PORT of a running Ray cluster's head")
    p.add_argument("--num-samples", type=int, default=None, help="overrides num_samples")
    p.add_argument("--max-concurrent", type=int, default=None, help="overrides max_concurrent")
    p.add_argument("--resume", action="store_true", help="continue the interrupted sweep in DIR")
    p.add_argument("--out", default=None, help="output folder (default runs/sweep/<config name>)")
    args = p.parse_args(argv)
    for key in ("num_samples", "max_concurrent"):
        value = getattr(args, key)
        if value is not None and value < 1:
            p.error(f"--{key.replace('_', '-')} must be >= 1")
        if value is not None and args.resume:
            p.error(f"--{key.replace('_', '-')} cannot change on --resume (the sweep keeps it)")
    return args


def prepare(args) -> tuple[dict, Path]:
    """The checked config (on ``--resume``: the sweep's own) and the absolute output folder."""
    config = load_config(args.config)
    for key in ("num_samples", "max_concurrent"):
        if getattr(args, key) is not None:
            config[key] = getattr(args, key)
    out = Path(args.out or Path("runs", "sweep", Path(args.config).stem)).resolve()
    saved = out / "sweep.yml"
    if args.resume:
        if not (out / "trials").exists():
            raise SweepConfigError(f"--resume: {out} holds no sweep")
        before = yaml.load(saved.read_text(), Loader=_Loader)
        if _without_counts(before) != _without_counts(config):
            raise SweepConfigError(f"{args.config} differs from the sweep {saved} began")
        config = before
    elif (out / "trials").exists():
        raise SweepConfigError(f"{out} holds a sweep: --resume continues it; or another --out")
    else:
        out.mkdir(parents=True, exist_ok=True)
        saved.write_text(yaml.safe_dump(config, sort_keys=False))
    if "agent" in config["trial"]:  # folders: absolute paths, since the trials run elsewhere
        config["trial"]["agent"] = _absolute_agents(config["trial"]["agent"])
    return config, out


def make_tuner(config: dict, out: Path, resume: bool):
    from ray import tune
    from ray.tune.logger import CSVLoggerCallback, JsonLoggerCallback

    trainable = tune.with_resources(run_trial, {"cpu": 1})
    if resume:
        return tune.Tuner.restore(
            str(out / "trials"), trainable, resume_unfinished=True, restart_errored=True
        )
    trial, samples = tune_space(config)
    progress = _progress_callback(config["metric"], list(find_spaces(trial)), config)
    # Tune's JSON and CSV records without its TensorBoard files (and their NaN warnings)
    loggers = [JsonLoggerCallback(), CSVLoggerCallback()]
    return tune.Tuner(
        trainable,
        param_space=to_tune(trial),
        tune_config=tune.TuneConfig(
            metric=config["metric"],
            mode=config["mode"],
            num_samples=samples,
            max_concurrent_trials=config.get("max_concurrent"),
            scheduler=make_scheduler(config),
            trial_dirname_creator=_trial_dirname,
        ),
        run_config=tune.RunConfig(
            name="trials", storage_path=str(out), verbose=0, callbacks=[*loggers, progress]
        ),
    )


def main(argv=None) -> int:
    args = parse_args(argv)
    try:
        config, out = prepare(args)
    except SweepConfigError as e:
        print(f"error: {e}", file=sys.stderr)
        return 2
    from contactgym.integrations import init_ray

    os.environ.setdefault("TUNE_GLOBAL_CHECKPOINT_S", "2")  # keep the resume state fresh
    os.environ.setdefault("TUNE_DISABLE_AUTO_CALLBACK_LOGGERS", "1")  # make_tuner picks them
    try:
        ray = init_ray(args.address)
    except ImportError as e:
        print(f"error: {e}", file=sys.stderr)
        return 2
    # failed trials: a line each from the progress callback, not Tune's tracebacks
    logging.getLogger("ray.tune").setLevel(logging.CRITICAL)
    metric, total = config["metric"], count_trials(config)
    if args.resume:
        kept = len(list((out / "trials").glob("*/trial_result.json")))
        print(f"resuming {out}: {kept} of {total} trials finished before", flush=True)
    else:
        cpus = int(ray.cluster_resources().get("CPU", 0))
        where = f"the Ray cluster at {args.address}" if args.address else "local Ray"
        at_once = config.get("max_concurrent", cpus)
        print(f"{total} trials, {at_once} at once, on {where} ({cpus} CPUs) -> {out}", flush=True)
    results = make_tuner(config, out, args.resume).fit()

    spaces = find_spaces(tune_space(config)[0])
    rows = result_rows(results, metric, list(spaces))
    best = best_row(rows, metric, config["mode"])
    write_tables(rows, out, config, list(spaces), best)
    figure = plot(rows, out, config, spaces)
    if best is not None:
        print(f"best: trial {best['trial']}, {metric} {evaluate._fmt(best[metric])}")
        print("  config: " + json.dumps(jsonable(best["_config"])))
    else:
        print(f"no trial finished with a finite {metric}")
    failed = sum(r["status"] == "error" for r in rows)
    wrote = f"{out / 'sweep.csv'}, {out / 'sweep.md'}" + (f" and {figure}" if figure else "")
    print(f"wrote {wrote}" + (f"; {failed} trials failed" if failed else ""))
    return 1 if failed or best is None else 0


def _without_counts(config: dict) -> dict:
    return {k: v for k, v in config.items() if k not in ("num_samples", "max_concurrent")}


def _trial_dirname(trial) -> str:
    return f"trial_{trial.trial_id.rpartition('_')[2]}"


def _absolute_agents(node):
    space = _space(node)
    if space is not None:
        kind, arg = space
        return {kind: [str(Path(a).resolve()) for a in arg]}
    return str(Path(node).resolve())


if __name__ == "__main__":
    raise SystemExit(main())
