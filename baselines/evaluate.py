"""The baseline evaluation (the main job): every (env, scenario, baseline) on the papers' scenarios.

    python -m baselines.evaluate [--env ID ...] [--baseline NAME ...] [--scenario NAME ...]
                                 [--seeds N] [--quick | --full] [--out DIR] [--no-plots]
                                 [--workers N | --ray [--address HOST:PORT]] [--resume]
                                 [--policy PATH.zip [--algo ppo|sac|dqn]
                                  [--wrapper none|gains|impedance] [--wrapper-kwargs JSON]
                                  [--name NAME]]

Each env module publishes ``evaluation_cases(quick)``: the scenarios, baselines, seeds and the
paper's reported figures. For every case and seed this script runs one episode with the analytic
baseline, records ``info["episode_metrics"]``, and writes

- ``DIR/episodes.jsonl``: one line per episode as it finishes (its metrics and wall time), and
  ``DIR/episodes/<key>.npz``, its time series for the plots (a few hundred MB for ``--full``);
  ``--resume`` after an interruption runs only the episodes these do not hold yet;
- ``DIR/results.json``: a list of ``{"env", "scenario", "baseline", "seed", "metrics", "paper",
  "wall_s"}`` records (non-finite numbers are written as the strings "inf", "-inf", "nan");
- ``DIR/results.md``: our figures next to the papers' (mean and spread over seeds);
- PNG plots that reproduce the papers' figures (from ``contactgym.reports``).

Episodes run one after the other by default; ``--workers N`` spreads them over N local processes
(one PyBullet client each), ``--ray`` over Ray tasks (one CPU each) on this machine or, with
``--address``, on a running Ray cluster (needs the ``distributed`` extra). Whatever the order in
which episodes finish, ``results.json`` and ``results.md`` list them in the serial run's order.
Ctrl-C stops the run at once (the episodes still running are dropped, the finished ones stay in
``episodes.jsonl`` for ``--resume``). Progress: a bar on a terminal, else a plain line every
10 % or 30 s on stdout (a log).

``--policy`` adds an agent (a stable-baselines3 model; a ``baselines.train`` run folder's
brings its env, algo, wrapper and VecNormalize statistics, see :func:`load_agent`) as one more
row, ``policy:<name>``, under the analytic rows of every case it can act on (one per setting,
see :func:`policy_jobs`), with ``policy:random`` (uniform samples of its action space, seeded
per episode) and the normalised score (0 = random, 100 = the best analytic baseline, see
:func:`normalized_scores`) in ``results.json`` and ``results.md``. Without ``--env``: the agent's
own env, both regimes. ``--scenario training`` replays the run's own final evaluation.
:func:`score_policy` does the same for any callable ``obs -> action`` from Python.

The default is the quick set (a few minutes on a 2-core laptop); ``--full`` runs the complete
reproductions. Runs are seeded: a second run with the same seeds gives the same numbers.
"""

from __future__ import annotations

import argparse
import contextlib
import hashlib
import json
import math
import multiprocessing
import os
import shutil
import signal
import sys
import threading
import time
from collections import defaultdict
from importlib import import_module
from pathlib import Path

import gymnasium as gym
import numpy as np

import contactgym
from baselines.progress import Progress
from contactgym.registration import ENTRY_POINTS, HARDWARE_IDS

#: the regimes (``--conditions``): an ideal case runs on the env's id, a hardware case on its
#: ``*Hardware-v0`` id (the papers' experimental conditions)
REGIMES = ("ideal", "hardware")

#: the robustness grid (``--robustness``): force-sensor noise std (N) x contact friction mu,
#: constructor arguments on the ideal profile (an env without one of them sweeps the other)
ROBUSTNESS_NOISE = (0.0, 0.25, 0.5, 1.0, 2.0)
ROBUSTNESS_FRICTION = (0.0, 0.1, 0.2, 0.3)

#: env id -> module with ``plot(runs, out_dir)`` (the paper-figure reproductions)
REPORTS = {
    "contactgym/SurfaceTracking-v0": "contactgym.reports.surface",
    "contactgym/Teleoperation-v0": "contactgym.reports.teleoperation",
    "contactgym/CooperativeGrasp-v0": "contactgym.reports.cooperative",
    "contactgym/Impact-v0": "contactgym.reports.impact",
    "contactgym/ArmImpact-v0": "contactgym.reports.impact",
    "contactgym/CartesianRegulation-v0": "contactgym.reports.cartesian",
}


def env_module(env_id: str):
    return import_module(ENTRY_POINTS[env_id].partition(":")[0])


def base_id(env_id: str) -> str:
    """The env id of a ``*Hardware-v0`` id (any other id: itself)."""
    return HARDWARE_IDS.get(env_id, env_id)


def hardware_id(env_id: str) -> str | None:
    """The ``*Hardware-v0`` id of an env id (None where the env has no conditions)."""
    return next((hw for hw, base in HARDWARE_IDS.items() if base == env_id), None)


def regime_of(env_id: str) -> str:
    """The regime an env id runs in: hardware for a ``*Hardware-v0`` id, else ideal."""
    return "hardware" if env_id in HARDWARE_IDS else "ideal"


def regime(case: dict) -> str:
    return case.get("conditions", "ideal")


def identity(env_id: str, case: dict, seed: int) -> dict:
    """What names an episode in every record: env, scenario, baseline, conditions, seed."""
    return {
        "env": env_id,
        "scenario": case["scenario"],
        "baseline": case["baseline"],
        "conditions": regime(case),
        "seed": seed,
    }


def cases_for(env_id: str, quick: bool) -> list[dict]:
    """The env module's cases; a module holding several envs tags each case with "env_id"."""
    module = env_module(env_id)
    if not hasattr(module, "evaluation_cases"):
        return []
    return [c for c in module.evaluation_cases(quick=quick) if c.get("env_id", env_id) == env_id]


def robustness_cases_for(env_id: str) -> list[dict]:
    """The robustness grid of an env: each of its ``robustness_cases()`` (one per baseline) at
    every (force noise, friction) cell the env has conditions for, on the ideal profile."""
    module = env_module(env_id)
    if not hasattr(module, "robustness_cases"):
        return []
    specs = contactgym._env_class(env_id)._condition_specs
    noises = ROBUSTNESS_NOISE if "force_noise" in specs else (None,)
    frictions = ROBUSTNESS_FRICTION if "friction" in specs else (None,)
    if noises == (None,) and frictions == (None,):
        return []
    out = []
    for case in module.robustness_cases():
        if case.get("env_id", env_id) != env_id:
            continue
        for sigma in noises:
            for mu in frictions:
                axes = (("force_noise", sigma), ("friction", mu))
                cell = {k: v for k, v in axes if v is not None}
                label = " ".join(f"{k}={v:g}" for k, v in cell.items())
                out.append(
                    {
                        **case,
                        "scenario": f"{case['scenario']} {label}",
                        "robustness": {"scenario": case["scenario"], **cell},
                        "env_kwargs": {**case.get("env_kwargs", {}), **cell},
                    }
                )
    return out


def run_episode(env_id: str, case: dict, seed: int):
    """One seeded episode of a case's baseline (of its agent where ``case["agent"]``); returns
    (metrics, the environment parameters ``info["episode_params"]`` where the env draws some,
    episode_log, wall seconds)."""
    if "agent" in case:
        return _agent_episode(env_id, case, seed)
    start = time.perf_counter()
    env = gym.make(env_id, **case.get("env_kwargs", {}))
    try:
        obs, _ = env.reset(seed=seed, options=case.get("reset_options") or None)
        policy = contactgym.make_baseline(env, case["baseline"], **case.get("gains", {}))
        policy.reset(seed=seed)
        return (*_to_the_end(env, policy, obs), time.perf_counter() - start)
    finally:
        env.close()


def _to_the_end(env, act, obs) -> tuple[dict, dict, dict]:
    """Step ``env`` with ``act(obs)`` until the episode ends: (episode_metrics, episode_params,
    the episode log as arrays)."""
    while True:
        obs, _, terminated, truncated, info = env.step(act(obs))
        if terminated or truncated:
            break
    log = getattr(env.unwrapped, "episode_log", None)
    log = {k: np.array(v) for k, v in log.items()} if log else {}
    return info.get("episode_metrics", {}), info.get("episode_params", {}), log


def jsonable(value):
    if isinstance(value, dict):
        return {k: jsonable(v) for k, v in value.items()}
    if isinstance(value, (list, tuple)):
        return [jsonable(v) for v in value]
    if isinstance(value, (bool, np.bool_)):
        return bool(value)
    if isinstance(value, (int, np.integer)):
        return int(value)
    if isinstance(value, (float, np.floating)):
        v = float(value)
        return v if math.isfinite(v) else str(v)
    if isinstance(value, np.ndarray):
        return jsonable(value.tolist())
    return value


def from_jsonable(value):
    """Undo :func:`jsonable`'s strings for non-finite numbers ("inf", "-inf", "nan")."""
    if isinstance(value, dict):
        return {k: from_jsonable(v) for k, v in value.items()}
    if isinstance(value, list):
        return [from_jsonable(v) for v in value]
    if value in ("inf", "-inf", "nan"):
        return float(value)
    return value


def _fmt(v) -> str:
    if isinstance(v, (bool, np.bool_)):
        return "yes" if v else "no"
    if isinstance(v, (int, np.integer)):
        return str(int(v))
    if isinstance(v, (float, np.floating)):
        v = float(v)
        if not math.isfinite(v):
            return str(v)
        return f"{v:.4g}"
    return str(v)


def _summary(values: list):
    """Mean (and spread) of one metric over seeds, as text."""
    if all(isinstance(v, (bool, np.bool_)) for v in values):
        return (
            f"{sum(bool(v) for v in values)}/{len(values)}" if len(values) > 1 else _fmt(values[0])
        )
    nums = [float(v) for v in values if isinstance(v, (int, float, np.integer, np.floating))]
    if len(nums) != len(values):
        return ", ".join(_fmt(v) for v in values)
    if len(nums) == 1:
        return _fmt(nums[0])
    arr = np.array(nums)
    if not np.all(np.isfinite(arr)):
        return f"{_fmt(float(np.median(arr)))} (median)"
    return f"{_fmt(arr.mean())} ± {_fmt(arr.std())}"


def markdown_table(records: list[dict]) -> str:
    """Per env, one row per (scenario, baseline, conditions) and one column per metric; the
    hardware row of a case follows its ideal row (the regimes side by side). A cell reads
    ``ours`` or ``ours [paper: reported]`` where the paper reports that figure (the paper's
    figures are hardware results for some runs and simulations for others: the env's manual
    says which, and what differs)."""
    groups = defaultdict(list)
    for r in records:
        conditions = r.get("conditions", "ideal")
        groups[(base_id(r["env"]), r["scenario"], r["baseline"], conditions)].append(r)
    # the hardware row right after the ideal row of the same scenario and baseline
    order = {k: i for i, k in enumerate(dict.fromkeys(k[:3] for k in groups))}
    keys_sorted = sorted(groups, key=lambda k: (order[k[:3]], REGIMES.index(k[3])))
    regimes = {k[3] for k in groups}
    out = []
    for env_id in dict.fromkeys(base_id(r["env"]) for r in records):
        rows = [(k, groups[k]) for k in keys_sorted if k[0] == env_id]
        keys = list(dict.fromkeys(m for _, rs in rows for r in rs for m in r["metrics"]))
        keys += [m for _, rs in rows for m in (rs[0].get("paper") or {}) if m not in keys]
        keys = list(dict.fromkeys(keys))
        out.append(f"\n### {env_id}\n")
        if "hardware" in regimes:
            out.append(f"(hardware rows: {hardware_id(env_id) or 'no hardware id'})\n")
        out.append("| scenario | baseline | conditions | seeds | " + " | ".join(keys) + " |")
        out.append("|---|---|---|---|" + "---|" * len(keys))
        for (_, scenario, baseline, conditions), rs in rows:
            paper = rs[0].get("paper") or {}
            cells = []
            for k in keys:
                ours = [r["metrics"][k] for r in rs if k in r["metrics"]]
                cell = _summary(ours) if ours else "—"
                if k in paper:
                    cell += f" [paper: {_fmt(paper[k])}]"
                cells.append(cell)
            out.append(
                f"| {scenario} | {baseline} | {conditions} | {len(rs)} | "
                + " | ".join(cells)
                + " |"
            )
        trained = {
            r["baseline"]: r.get("trained_on")
            for _, rs in rows
            for r in rs
            if "agent" in r and r["baseline"] != RANDOM_POLICY
        }
        for baseline, env in trained.items():
            where = (
                f"trained on {env} ({regime_of(env)} regime)" if env else "training not recorded"
            )
            out.append(f"\n{baseline}: {where}.")
    return "\n".join(out) + "\n"


def robustness_table(records: list[dict]) -> str:
    """Per env and baseline, the main metric over the grid: a row per force-noise std, a column
    per friction coefficient; a cell is the mean over seeds, with ``!`` where an episode lost
    contact and ``unstable`` where one blew up."""
    out = []
    groups = defaultdict(list)
    for r in records:
        cell = r["robustness"]
        groups[(r["env"], cell["scenario"], r["baseline"])].append(r)
    for (env_id, scenario, baseline), rs in groups.items():
        metric, label = rs[0]["metric"], rs[0].get("metric_label", rs[0]["metric"])
        noises = list(dict.fromkeys(r["robustness"].get("force_noise") for r in rs))
        frictions = list(dict.fromkeys(r["robustness"].get("friction") for r in rs))
        out.append(f"\n### {env_id}: {baseline} on {scenario}, {label}\n")
        head = ["force noise std (N) \\ friction"]
        head += ["—" if mu is None else f"mu = {mu:g}" for mu in frictions]
        out.append("| " + " | ".join(head) + " |")
        out.append("|---" * len(head) + "|")
        for sigma in noises:
            cells = ["—" if sigma is None else f"{sigma:g}"]
            for mu in frictions:
                here = [
                    r
                    for r in rs
                    if r["robustness"].get("force_noise") == sigma
                    and r["robustness"].get("friction") == mu
                ]
                cells.append(_robustness_cell(here, metric))
            out.append("| " + " | ".join(cells) + " |")
    if out:
        out.append(
            "\n``!``: an episode of that cell lost contact (episode_metrics' contact-loss count "
            "above 0); ``dropped``: the grasp let the box fall (the figure is that of the "
            "episode until the drop); ``unstable``: an episode blew up (or tripped the "
            "plausibility bound).\n"
        )
    return "\n".join(out) + "\n"


def _robustness_failure(records: list[dict]) -> str | None:
    """How an episode of a cell failed, worst first: ``unstable`` (it blew up or tripped the
    plausibility bound), ``dropped`` (the grasp let the object fall), ``!`` (it lost contact),
    or None."""
    metrics = [r["metrics"] for r in records]
    if any(m.get("unstable") for m in metrics):
        return "unstable"
    if any(m.get("dropped") for m in metrics):
        return "dropped"
    losses = [
        v
        for m in metrics
        for k, v in m.items()
        if "contact_loss" in k and isinstance(v, (int, float)) and not isinstance(v, bool)
    ]
    return "!" if any(v > 0 for v in losses) else None


def _robustness_cell(records: list[dict], metric: str) -> str:
    if not records:
        return "—"
    failure = _robustness_failure(records)
    if failure == "unstable":
        return failure
    values = [float(r["metrics"][metric]) for r in records if metric in r["metrics"]]
    text = _fmt(float(np.mean(values))) if values else "—"
    return text if failure is None else f"{text} {failure}"


def robustness_plots(records: list[dict], out_dir: Path) -> list[str]:
    """One PNG per env: the main metric against the force-noise std, a line per friction
    coefficient, a panel per baseline (log scale: the metric spans decades)."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    paths = []
    by_env = defaultdict(list)
    for r in records:
        by_env[r["env"]].append(r)
    for env_id, rs in by_env.items():
        panels = list(dict.fromkeys((r["robustness"]["scenario"], r["baseline"]) for r in rs))
        fig, axes = plt.subplots(1, len(panels), figsize=(4.2 * len(panels), 3.4), squeeze=False)
        for ax, (scenario, baseline) in zip(axes[0], panels, strict=True):
            mine = [
                r
                for r in rs
                if r["robustness"]["scenario"] == scenario and r["baseline"] == baseline
            ]
            metric, label = mine[0]["metric"], mine[0].get("metric_label", mine[0]["metric"])
            frictions = list(dict.fromkeys(r["robustness"].get("friction") for r in mine))
            failed_any = False
            for mu in frictions:
                pts, cells = defaultdict(list), defaultdict(list)
                for r in mine:
                    if r["robustness"].get("friction") == mu and metric in r["metrics"]:
                        x = r["robustness"].get("force_noise", 0.0)
                        pts[x].append(float(r["metrics"][metric]))
                        cells[x].append(r)
                xs = sorted(pts)
                ys = [max(float(np.mean(pts[x])), 1e-6) for x in xs]
                (line,) = ax.plot(
                    xs, ys, "o-", label="no friction axis" if mu is None else f"mu = {mu:g}"
                )
                bad = [i for i, x in enumerate(xs) if _robustness_failure(cells[x])]
                if bad:  # a failed cell is drawn as a cross: its figure is not a result
                    failed_any = True
                    ax.plot(
                        [xs[i] for i in bad],
                        [ys[i] for i in bad],
                        "x",
                        ms=11,
                        mew=2,
                        color=line.get_color(),
                    )
            if failed_any:
                ax.plot([], [], "x", color="k", label="lost contact, dropped or blew up")
            ax.set_yscale("log")
            ax.set_xlabel("force-sensor noise std (N)")
            ax.set_ylabel(label)
            ax.set_title(f"{baseline} on {scenario}", fontsize=9)
            ax.grid(True, which="both", alpha=0.3)
            ax.legend(fontsize=7)
        fig.suptitle(f"{env_id.partition('/')[2]}: robustness (ideal profile + noise, friction)")
        fig.tight_layout()
        path = out_dir / f"robustness_{env_id.partition('/')[2].removesuffix('-v0')}.png"
        fig.savefig(path, dpi=110)
        plt.close(fig)
        paths.append(str(path))
    return paths


def make_plots(env_id: str, runs: list, out_dir: Path) -> list[str]:
    name = REPORTS.get(env_id)
    if name is None:
        return []
    try:
        module = import_module(name)
    except ModuleNotFoundError:
        return []
    import matplotlib

    matplotlib.use("Agg")
    return [str(p) for p in module.plot(runs, str(out_dir))]


# ------------------------------------------------------------------------------------ agents
#: the prefix of an agent's ``baseline`` in the records ("policy:<name>"); "policy:random" is
#: the random policy of the normalised score (uniform samples of the agent's action space)
POLICY_PREFIX = "policy:"
RANDOM_POLICY = POLICY_PREFIX + "random"

#: the metric of the normalised score (lower is better) of the envs whose module has no
#: ``robustness_cases()`` metric; the others use their first robustness case's
PRIMARY_METRICS = {"contactgym/CartesianRegulation-v0": "final_err_mm"}

#: the run's own evaluation (its env kwargs, reset options and eval seeds), a scenario of its
#: own that ``--scenario training`` selects for an agent with a run folder
TRAINING_SCENARIO = "training"

WRAPPER_NAMES = ("none", "gains", "impedance")


def primary_metric(env_id: str) -> str | None:
    """The normalised score's metric of an env id (lower is better; None: the env has none)."""
    env_id = base_id(env_id)
    if env_id in PRIMARY_METRICS:
        return PRIMARY_METRICS[env_id]
    module = env_module(env_id)
    for case in getattr(module, "robustness_cases", list)():
        if case.get("env_id", env_id) == env_id:
            return case["metric"]
    return None


def is_policy(baseline: str) -> bool:
    return baseline.startswith(POLICY_PREFIX)


def _run_folder(path: Path) -> Path | None:
    """The ``baselines.train`` folder a model zip belongs to (its own folder, or the folder
    above ``checkpoints/``), None where neither holds a run's ``config.json`` or ``eval.json``."""
    for folder in (path.parent, path.parent.parent):
        if (folder / "config.json").exists() or (folder / "eval.json").exists():
            return folder
    return None


def load_agent(
    path,
    algo: str | None = None,
    wrapper: str | None = None,
    wrapper_kwargs: dict | None = None,
    name: str | None = None,
    env_id: str | None = None,
) -> dict:
    """The description of a stable-baselines3 agent (a model zip) that :func:`run_episode`
    acts with: its algo, wrapper (with the driven baseline and keyword arguments), the env it was
    trained on, its VecNormalize statistics and its name. What a ``baselines.train`` run folder
    records (``config.json``, else ``eval.json``) is read; an explicit ``algo``, ``wrapper`` or
    ``env_id`` that contradicts it raises ``ValueError``, ``wrapper_kwargs`` update it (a
    ``"baseline"`` entry names the law a gains wrapper drives). Without a run folder ``algo`` is
    needed (``wrapper`` defaults to none). The statistics: ``vecnormalize.pkl`` next to
    ``model.zip``, ``<algo>_vecnormalize_<n>_steps.pkl`` next to a checkpoint."""
    path = Path(path)
    if not path.is_file():
        raise ValueError(f"no model file {str(path)!r}")
    folder = _run_folder(path)
    config = {}
    if folder is not None:
        for file in ("config.json", "eval.json"):
            if (folder / file).exists():
                config = from_jsonable(json.loads((folder / file).read_text()))
                source = folder / file
                break
    kwargs = dict(config.get("wrapper_kwargs") or {})
    kwargs.update(wrapper_kwargs or {})
    baseline = kwargs.pop("baseline", None)
    for option, given, recorded in (
        ("--algo", algo, config.get("algo")),
        ("--wrapper", wrapper, config.get("wrapper")),
        ("--wrapper-kwargs baseline", baseline, config.get("baseline")),
    ):
        if given is not None and recorded is not None and given != recorded:
            raise ValueError(f"{option} {given} contradicts {source}, which says {recorded}")
    trained_on = config.get("env")
    if env_id is not None and trained_on is not None and base_id(env_id) != base_id(trained_on):
        raise ValueError(f"the agent was trained on {trained_on} ({source}), not on {env_id}")
    algo = algo or config.get("algo")
    if algo not in ("ppo", "sac", "dqn"):
        raise ValueError(
            f"{path} has no run folder saying its algorithm: give --algo ppo, sac or dqn"
            if algo is None
            else f"unknown algo {algo!r}; expected ppo, sac or dqn"
        )
    wrapper = wrapper or config.get("wrapper") or "none"
    if wrapper not in WRAPPER_NAMES:
        raise ValueError(f"unknown wrapper {wrapper!r}; expected one of {WRAPPER_NAMES}")
    baseline = baseline or config.get("baseline")
    if wrapper == "gains" and baseline is None:
        raise ValueError(
            "a gains agent needs the baseline it drives: --wrapper-kwargs '{\"baseline\": NAME}'"
        )
    if path.name == "model.zip":
        stats = path.with_name("vecnormalize.pkl")
    else:  # a checkpoint: CheckpointCallback's names
        stats = path.with_name(path.stem.replace(f"{algo}_", f"{algo}_vecnormalize_", 1) + ".pkl")
    if config.get("normalize") and not stats.exists():
        raise ValueError(f"{source} says the run normalises its observations; {stats} is missing")
    name = name or (folder.name if folder is not None else path.stem)
    if name == RANDOM_POLICY.removeprefix(POLICY_PREFIX):
        raise ValueError("the name 'random' is the random policy's; pass another --name")
    run = None
    if config.get("eval_seeds") is not None and trained_on is not None:
        run = {
            "env_kwargs": config.get("env_kwargs") or {},
            "reset_options": config.get("reset_options") or {},
            "seeds": [int(s) for s in config["eval_seeds"]],
            "compare": list(config.get("compare") or config.get("analytic") or []),
        }
    return {
        "name": name,
        "path": str(path.resolve()),
        "algo": algo,
        "wrapper": wrapper,
        "baseline": baseline,
        "wrapper_kwargs": kwargs,
        "vecnormalize": str(stats.resolve()) if stats.exists() else None,
        "trained_on": trained_on,
        "run": run,
    }


_AGENTS: dict[str, tuple] = {}  # a process's loaded models: spec (as JSON) -> (model, act)


def _loaded(spec: dict) -> tuple:
    """(model, act) of an agent spec, loaded once per process; ``act`` is deterministic."""
    key = json.dumps(jsonable(spec), sort_keys=True)
    if key not in _AGENTS:
        try:
            import stable_baselines3 as sb3
            import torch
        except ImportError:
            raise SystemExit(
                "--policy needs stable-baselines3 (the rl extra: pip install 'contactgym[rl]')"
            ) from None
        from baselines.train import agent_act

        torch.set_num_threads(1)
        cls = {"ppo": sb3.PPO, "sac": sb3.SAC, "dqn": sb3.DQN}[spec["algo"]]
        model = cls.load(spec["path"])
        normalize = None
        if spec.get("vecnormalize"):
            import pickle

            with open(spec["vecnormalize"], "rb") as f:
                stats = pickle.load(f)  # a VecNormalize without its vec env: the statistics
            stats.training = False
            normalize = stats.normalize_obs
        _AGENTS[key] = (model, agent_act(model, normalize))
    return _AGENTS[key]


def agent_env(env_id: str, case: dict, agent: dict):
    """The env an agent acts in for a case: the case's env kwargs, inside the agent's wrapper
    (a gains wrapper drives the agent's baseline, with the case's fixed gains under the
    agent's ``baseline_kwargs``)."""
    from baselines.train import wrap

    kwargs = dict(agent.get("wrapper_kwargs") or {})
    if agent["wrapper"] == "gains" and case.get("gains"):
        kwargs["baseline_kwargs"] = {**case["gains"], **(kwargs.get("baseline_kwargs") or {})}
    env = gym.make(env_id, **case.get("env_kwargs", {}))
    try:
        return wrap(env, agent["wrapper"], agent.get("baseline"), kwargs)
    except Exception:
        env.close()
        raise


def _agent_episode(env_id: str, case: dict, seed: int, act=None):
    """One seeded episode of a case's agent (``case["agent"]``): the loaded model, ``act``
    where given, or, for the random policy, uniform samples of the action space seeded with
    ``seed``. Returns what :func:`run_episode` does."""
    start = time.perf_counter()
    agent = case["agent"]
    env = agent_env(env_id, case, agent)
    try:
        obs, _ = env.reset(seed=seed, options=case.get("reset_options") or None)
        if agent.get("random"):
            space = env.action_space
            space.seed(seed)

            def act(_obs):
                return space.sample()

        elif act is None:
            act = _loaded(agent)[1]
        return (*_to_the_end(env, act, obs), time.perf_counter() - start)
    finally:
        env.close()


def _agent_case(case: dict, agent: dict, baseline: str, trained_on) -> dict:
    """A case's setting (scenario, conditions, env kwargs, reset options, seeds, fixed gains)
    for an agent: no paper figures, the analytic baseline's name replaced."""
    keep = ("scenario", "env_id", "conditions", "env_kwargs", "reset_options", "seeds")
    out = {k: case[k] for k in keep if k in case}
    if agent["wrapper"] == "gains" and case.get("gains"):
        out["gains"] = case["gains"]
    return {**out, "baseline": baseline, "agent": agent, "trained_on": trained_on}


def setting_key(env_id: str, case: dict) -> str:
    """What makes two cases the same episodes for an agent: the env id (its regime), the env
    kwargs and the reset options (not the scenario's name, nor the analytic baseline)."""
    setting = [env_id, regime(case), case.get("env_kwargs") or {}, case.get("reset_options") or {}]
    return json.dumps(jsonable(setting), sort_keys=True)


def _acts_on(env_id: str, case: dict, agent: dict, spaces) -> bool:
    """Whether the agent can act in a case: its wrapper applies there and, where the agent's
    ``spaces`` (observation, action) are known, the case's env has the same ones."""
    try:
        env = agent_env(env_id, case, agent)
    except ValueError:
        return False
    try:
        return spaces is None or (env.observation_space, env.action_space) == tuple(spaces)
    finally:
        env.close()


def policy_jobs(args, agent: dict, spaces=None) -> list[tuple[str, dict, int]]:
    """The (env id, case, seed) episodes of an agent (``baseline`` "policy:<name>") and of the
    random policy in its action space ("policy:random") on every case of the selection it can
    act on (see :func:`_acts_on`): one per setting (:func:`setting_key`: several analytic
    scenarios on the same episodes give one agent row, named after the first), with the
    cases' seeds; with a gains wrapper only the cases of the baseline it drives. ``--baseline``
    filters the analytic rows only. ``--scenario training`` adds the run's own evaluation (see
    :data:`TRAINING_SCENARIO`)."""
    full = argparse.Namespace(**{**vars(args), "baseline": None})
    random_agent = {k: agent.get(k) for k in ("wrapper", "baseline", "wrapper_kwargs")}
    random_agent.update(name="random", random=True)
    groups: dict[str, tuple[str, dict, list]] = {}
    candidates = plan(full)
    if agent.get("run") and args.scenario and TRAINING_SCENARIO in args.scenario:
        run = agent["run"]
        env_id = agent["trained_on"]
        case = {
            "scenario": TRAINING_SCENARIO,
            "conditions": regime_of(env_id),
            "env_kwargs": run["env_kwargs"],
            "reset_options": run["reset_options"],
        }
        seeds = range(args.seeds) if args.seeds else run["seeds"]
        candidates += [(env_id, case, int(s)) for s in seeds]
    for env_id, case, seed in candidates:
        if (
            agent["wrapper"] == "gains"
            and case.get("baseline", agent["baseline"]) != agent["baseline"]
        ):
            continue
        key = setting_key(env_id, case)
        if agent["wrapper"] == "gains":  # the driven baseline's fixed gains are the agent's too
            key += json.dumps(jsonable(case.get("gains") or {}), sort_keys=True)
        if key not in groups:
            groups[key] = (env_id, case, [])
        if seed not in groups[key][2]:
            groups[key][2].append(seed)
    jobs = []
    for env_id, case, seeds in groups.values():
        if not _acts_on(env_id, case, agent, spaces):
            continue
        named = POLICY_PREFIX + agent["name"]
        for who, baseline in ((random_agent, RANDOM_POLICY), (agent, named)):
            mine = _agent_case(case, who, baseline, agent.get("trained_on"))
            jobs.extend((env_id, mine, seed) for seed in seeds)
    return jobs


def training_jobs(args, agent: dict) -> list[tuple[str, dict, int]]:
    """The analytic baselines the run compared its agent with, on the run's own evaluation
    (``--scenario training``; nothing otherwise)."""
    run = agent.get("run")
    if not run or not args.scenario or TRAINING_SCENARIO not in args.scenario:
        return []
    env_id = agent["trained_on"]
    seeds = range(args.seeds) if args.seeds else run["seeds"]
    jobs = []
    for name in run["compare"]:
        if args.baseline and name not in args.baseline:
            continue
        case = {
            "scenario": TRAINING_SCENARIO,
            "baseline": name,
            "conditions": regime_of(env_id),
            "env_kwargs": run["env_kwargs"],
            "reset_options": run["reset_options"],
        }
        jobs.extend((env_id, case, int(s)) for s in seeds)
    return jobs


def ordered(jobs: list) -> list:
    """The jobs with each scenario's agent rows after its analytic rows (random policy first)."""
    first = {}
    for env_id, case, _ in jobs:
        first.setdefault((base_id(env_id), case["scenario"]), len(first))

    def rank(item):
        i, (env_id, case, _) = item
        name = case["baseline"]
        sub = 0 if not is_policy(name) else (1 if name == RANDOM_POLICY else 2)
        return first[(base_id(env_id), case["scenario"])], sub, i

    return [job for _, job in sorted(enumerate(jobs), key=rank)]


# --------------------------------------------------------------------------- normalised score
def episode_value(metrics: dict, metric: str) -> float | None:
    """An episode's value of the score's metric: NaN and an unstable (blown-up) episode count as
    +inf, the worst value; None where the episode has no such metric."""
    if metrics.get("unstable"):
        return math.inf
    if metric not in metrics:
        return None
    v = metrics[metric]
    if isinstance(v, bool) or not isinstance(v, (int, float, np.integer, np.floating)):
        return None
    v = float(v)
    return math.inf if math.isnan(v) else v


def normalized(agent: float, random: float, best: float) -> tuple[float | None, str]:
    """100 (random - agent) / (random - best): 0 the random policy, 100 the best analytic
    baseline; (None, why) where the references give no scale; -inf for an agent that never
    reaches a finite value (inf or NaN: never settles, blows up) on a finite scale."""
    if not math.isfinite(best):
        return None, "no analytic baseline finite"
    if not math.isfinite(random):
        return None, "random policy not finite"
    if random <= best:
        return None, "random policy as good as the best analytic baseline"
    if not math.isfinite(agent):
        return -math.inf, "agent not finite"
    return 100.0 * (random - agent) / (random - best), ""


def normalized_scores(records: list[dict], settings: list[str] | None = None) -> dict:
    """Per policy ("policy:<name>", the random one excepted) and env (base id): the primary
    metric (:func:`primary_metric`), per case the random policy's and the best analytic
    baseline's mean over seeds, the policy's, its score (see :func:`normalized`), and the mean
    score over the cases that have one. A case: the records of one setting (``settings``, one
    key per record, see :func:`setting_key`; by default the env, scenario and conditions), so
    the best analytic baseline is the best of every scenario run on the agent's episodes."""
    values = defaultdict(lambda: defaultdict(list))  # case -> name -> [value per seed]
    where = {}  # case -> (env, scenario, conditions) of its random policy's rows
    for i, r in enumerate(records):
        metric = primary_metric(r["env"])
        v = None if metric is None else episode_value(r["metrics"], metric)
        conditions = r.get("conditions", "ideal")
        key = settings[i] if settings else (base_id(r["env"]), r["scenario"], conditions)
        if r["baseline"] == RANDOM_POLICY:
            where[key] = (base_id(r["env"]), r["scenario"], conditions)
        if v is not None:
            values[key][r["baseline"]].append(v)
    out = defaultdict(dict)
    for key, by_name in values.items():
        if RANDOM_POLICY not in by_name:
            continue
        env_id, scenario, conditions = where[key]
        means = {n: float(np.mean(v)) for n, v in by_name.items()}
        analytic = {n: v for n, v in means.items() if not is_policy(n)}
        best_name = min(analytic, key=analytic.get) if analytic else None
        best = analytic[best_name] if analytic else math.nan
        for name, value in means.items():
            if not is_policy(name) or name == RANDOM_POLICY:
                continue
            score, note = normalized(value, means[RANDOM_POLICY], best)
            env = out[name].setdefault(
                env_id, {"metric": primary_metric(env_id), "cases": [], "mean": None}
            )
            env["cases"].append(
                {
                    "scenario": scenario,
                    "conditions": conditions,
                    "policy": value,
                    "random": means[RANDOM_POLICY],
                    "best_analytic": best,
                    "best_baseline": best_name,
                    "score": score,
                    "note": note,
                }
            )
    for envs in out.values():
        for env in envs.values():
            scored = [c["score"] for c in env["cases"] if c["score"] is not None]
            env["mean"] = float(np.mean(scored)) if scored else None
            env["cases_scored"] = len(scored)
    return dict(out)


def attach_scores(records: list[dict], scores: dict) -> None:
    """Give each policy record its case's score and its env's mean (``"normalized_score"``)."""
    for r in records:
        env = scores.get(r["baseline"], {}).get(base_id(r["env"]))
        if env is None:
            continue
        for c in env["cases"]:
            if (c["scenario"], c["conditions"]) == (r["scenario"], r.get("conditions", "ideal")):
                r["normalized_score"] = {
                    "metric": env["metric"],
                    **{k: c[k] for k in ("score", "random", "best_analytic", "best_baseline")},
                    "note": c["note"],
                    "env_mean": env["mean"],
                }


def score_table(scores: dict) -> str:
    """The normalised scores as markdown: a row per case, a mean row per env."""
    if not scores:
        return ""
    out = [
        "\n### Normalised scores\n",
        "0 = the random policy (uniform samples of the agent's action space), 100 = the best "
        "analytic baseline, on the env's metric (lower is better; mean over seeds; an episode "
        "that blows up or whose metric is NaN counts as inf). A case scores -inf where the "
        "agent's mean is inf, and none where the references are not finite or do not differ.\n",
        "| policy | env | scenario | conditions | metric | random | best analytic | policy "
        "| score |",
        "|---|---|---|---|---|---|---|---|---|",
    ]
    for name, envs in scores.items():
        for env_id, env in envs.items():
            for c in env["cases"]:
                score = _fmt(c["score"]) if c["score"] is not None else f"— ({c['note']})"
                best = f"{_fmt(c['best_analytic'])} ({c['best_baseline']})"
                out.append(
                    f"| {name} | {env_id} | {c['scenario']} | {c['conditions']} | "
                    f"{env['metric']} | {_fmt(c['random'])} | {best} | {_fmt(c['policy'])} | "
                    f"{score} |"
                )
            mean = _fmt(env["mean"]) if env["mean"] is not None else "—"
            out.append(
                f"| {name} | {env_id} | **mean** ({env['cases_scored']}/{len(env['cases'])} "
                f"cases) | | | | | | **{mean}** |"
            )
    return "\n".join(out) + "\n"


def parse_args(argv):
    p = argparse.ArgumentParser(
        description="Evaluate the analytic baselines on the papers' "
        "scenarios and print our figures next to the papers'."
    )
    p.add_argument("--env", nargs="+", default=None, help="env ids (default: all registered)")
    p.add_argument("--baseline", nargs="+", default=None, help="only these baselines")
    p.add_argument(
        "--scenario",
        nargs="+",
        default=None,
        help="only these scenarios (with --policy of a baselines.train run, 'training' is the "
        "run's own final evaluation: its env kwargs, reset options and seeds)",
    )
    p.add_argument(
        "--seeds",
        type=int,
        default=None,
        help="seeds 0..N-1 for every case (default: each case's own seeds)",
    )
    mode = p.add_mutually_exclusive_group()
    mode.add_argument(
        "--quick",
        dest="quick",
        action="store_true",
        default=True,
        help="the quick set (default; a few minutes)",
    )
    mode.add_argument(
        "--full", dest="quick", action="store_false", help="the complete reproductions (longer)"
    )
    p.add_argument(
        "--conditions",
        default=None,
        help="the regimes to run, comma-separated: ideal (the exact world), hardware (the "
        "papers' experimental conditions, on the *Hardware-v0 ids); default both, or, with "
        "--env, the regime of each id named (<Name>-v0: ideal, <Name>Hardware-v0: hardware)",
    )
    p.add_argument(
        "--robustness",
        action="store_true",
        help="instead of the cases: each env's baselines over force-noise std "
        f"{list(ROBUSTNESS_NOISE)} N x friction {list(ROBUSTNESS_FRICTION)} (a table and a plot "
        "per env, in DIR/robustness.md)",
    )
    p.add_argument("--out", default="results", help="output folder (default: results/)")
    p.add_argument("--no-plots", action="store_true", help="skip the PNG plots")
    where = p.add_mutually_exclusive_group()
    where.add_argument(
        "--workers",
        type=int,
        default=1,
        help="local processes running episodes side by side (default 1: in this process)",
    )
    where.add_argument(
        "--ray", action="store_true", help="run the episodes as Ray tasks (one CPU each)"
    )
    p.add_argument(
        "--address",
        default=None,
        help="with --ray: HOST:PORT of a running Ray cluster (default: a local Ray instance)",
    )
    p.add_argument(
        "--resume",
        action="store_true",
        help="keep the episodes DIR/episodes.jsonl already holds and run only the missing ones",
    )
    agent = p.add_argument_group(
        "an agent as one more row of each table (with the random policy and the normalised score)"
    )
    agent.add_argument(
        "--policy",
        default=None,
        metavar="PATH.zip",
        help="a stable-baselines3 model; a baselines.train run folder's (model.zip or a "
        "checkpoint) brings its env, algo, wrapper and VecNormalize statistics",
    )
    agent.add_argument(
        "--algo", choices=("ppo", "sac", "dqn"), default=None, help="default: the run's"
    )
    agent.add_argument(
        "--wrapper", choices=WRAPPER_NAMES, default=None, help="default: the run's, else none"
    )
    agent.add_argument(
        "--wrapper-kwargs",
        default=None,
        help='JSON dict over the run\'s wrapper kwargs ("baseline": the law a gains agent drives)',
    )
    agent.add_argument(
        "--name", default=None, help="the agent's row: policy:NAME (default: the run folder's name)"
    )
    args = p.parse_args(argv)
    if args.workers < 1:
        p.error("--workers must be >= 1")
    if args.address and not args.ray:
        p.error("--address needs --ray")
    known = contactgym.env_ids()
    for env_id in args.env or []:
        if env_id not in known:
            p.error(f"unknown env {env_id!r}; registered: {known}")
    if args.conditions is not None:
        args.conditions = [c.strip() for c in args.conditions.split(",") if c.strip()]
        bad = [c for c in args.conditions if c not in REGIMES]
        if bad or not args.conditions:
            p.error(f"--conditions takes a comma-separated list of {REGIMES}, got {bad or '-'}")
    if args.seeds is not None and args.seeds < 1:
        p.error("--seeds must be >= 1")
    args.agent = None
    if args.policy is None:
        given = [o for o in ("algo", "wrapper", "wrapper_kwargs", "name") if getattr(args, o)]
        if given:
            p.error(f"--{given[0].replace('_', '-')} describes an agent: it needs --policy")
        return args
    if args.robustness:
        p.error("--policy scores an agent on the evaluation cases, not on --robustness")
    try:
        kwargs = json.loads(args.wrapper_kwargs) if args.wrapper_kwargs else {}
    except json.JSONDecodeError as e:
        p.error(f"--wrapper-kwargs must be JSON: {e}")
    if not isinstance(kwargs, dict):
        p.error(f"--wrapper-kwargs must be a JSON dict, got {kwargs!r}")
    try:
        args.agent = load_agent(
            args.policy,
            args.algo,
            args.wrapper,
            kwargs,
            args.name,
            (args.env or [None])[0],
        )
    except ValueError as e:
        p.error(str(e))
    trained_on = args.agent["trained_on"]
    for env_id in args.env or []:
        if trained_on is not None and base_id(env_id) != base_id(trained_on):
            p.error(f"the agent was trained on {trained_on}, not on {env_id}")
    if not args.env:  # the agent's own env, both regimes (as for the baselines)
        if trained_on is None:
            p.error(f"{args.policy} has no run folder saying its env: give --env ID")
        base = base_id(trained_on)
        args.env = [base] + ([hardware_id(base)] if hardware_id(base) else [])
    return args


def plan(args) -> list[tuple[str, dict, int]]:
    """The (env id, case, seed) episodes of the selection: a hardware case runs on its env's
    ``*Hardware-v0`` id; ``--env`` with a hardware id selects that env's hardware cases."""
    selected = args.env or contactgym.env_ids(hardware=False)
    envs = list(dict.fromkeys(base_id(e) for e in selected))
    jobs = []
    for env_id in envs:
        hw = hardware_id(env_id)
        regimes = getattr(args, "conditions", None)
        if regimes is None:  # both, or the regime of each id --env names
            named = [e for e in args.env or [] if base_id(e) == env_id]
            regimes = [("hardware" if e in HARDWARE_IDS else "ideal") for e in named] or REGIMES
        if getattr(args, "robustness", False):
            cases = robustness_cases_for(env_id)
        else:
            cases = [c for c in cases_for(env_id, args.quick) if regime(c) in regimes]
        for case in cases:
            if args.baseline and case["baseline"] not in args.baseline:
                continue
            scenario = case.get("robustness", {}).get("scenario", case["scenario"])
            if args.scenario and scenario not in args.scenario:
                continue
            run_id = env_id
            if regime(case) == "hardware":
                if hw is None:
                    raise ValueError(f"{env_id} has a hardware case but no hardware id")
                run_id = hw
            seeds = range(args.seeds) if args.seeds else case.get("seeds", [0])
            jobs.extend((run_id, case, int(s)) for s in seeds)
    return jobs


def job_key(env_id: str, case: dict, seed: int) -> str:
    """Names one episode across runs: the env, the whole case (its settings) and the seed."""
    text = json.dumps(jsonable({"env": env_id, "case": case, "seed": seed}), sort_keys=True)
    return hashlib.sha1(text.encode()).hexdigest()[:16]


def _serial(jobs):
    for i, job in enumerate(jobs):
        yield i, run_episode(*job)


def _ignore_sigint():
    # Ctrl-C reaches the whole process group: the parent alone stops the run, quietly
    signal.signal(signal.SIGINT, signal.SIG_IGN)


def _indexed_episode(item):
    i, job = item
    return i, run_episode(*job)


def _processes(jobs, workers: int):
    """Episodes over local processes, as they finish (forkserver: no PyBullet state is forked).

    Stopped early (Ctrl-C, an error), the pool's processes are terminated, not waited for.
    """
    methods = multiprocessing.get_all_start_methods()
    context = multiprocessing.get_context("forkserver" if "forkserver" in methods else "spawn")
    # leaving the block terminates the processes, whether their episodes have ended or not
    with context.Pool(workers, initializer=_ignore_sigint) as pool:
        yield from pool.imap_unordered(_indexed_episode, enumerate(jobs))


def _ray_tasks(jobs, ray):
    """Episodes as Ray tasks (one CPU each) of the initialised ``ray``, as they finish."""
    task = ray.remote(num_cpus=1)(run_episode)
    pending = {task.remote(*job): i for i, job in enumerate(jobs)}
    try:
        while pending:
            ready, _ = ray.wait(list(pending), num_returns=1)
            yield pending.pop(ready[0]), ray.get(ready[0])
    finally:
        for ref in pending:
            ray.cancel(ref)


@contextlib.contextmanager
def _interrupt_after():
    """Hold a Ctrl-C (SIGINT) that arrives inside the block until the block has finished.

    An interrupt in the middle of writing an episode's log would leave the archive half
    closed (``zipfile`` then fails on cleanup with its own error, not ``KeyboardInterrupt``);
    held, it is raised as ``KeyboardInterrupt`` once the record is complete.
    """
    if threading.current_thread() is not threading.main_thread():
        yield
        return
    caught = []
    previous = signal.signal(signal.SIGINT, lambda signum, frame: caught.append(signum))
    try:
        yield
    finally:
        signal.signal(signal.SIGINT, previous)
    if caught:
        raise KeyboardInterrupt


class _Store:
    """The per-episode record of a run: ``episodes.jsonl`` (metrics) and ``episodes/*.npz``.

    A line is appended once the episode's time series is on disk, so a line always has its
    log; a line cut short by a kill is ignored (that episode runs again on ``--resume``).
    """

    def __init__(self, out: Path, keep_logs: bool, resume: bool):
        self.lines, self.logs, self.keep_logs = out / "episodes.jsonl", out / "episodes", keep_logs
        if not resume:
            self.lines.unlink(missing_ok=True)
            shutil.rmtree(self.logs, ignore_errors=True)
        elif self.lines.exists():  # drop a line a kill cut short, so appends start a new line
            text = self.lines.read_bytes()
            if text and not text.endswith(b"\n"):
                self.lines.write_bytes(text[: text.rfind(b"\n") + 1])
        self.logs.mkdir(exist_ok=True)

    def done(self) -> dict[str, dict]:
        """key -> record of the finished episodes (with their logs where the plots need them)."""
        records = {}
        if self.lines.exists():
            for line in self.lines.read_text().splitlines():
                try:
                    record = json.loads(line)
                except json.JSONDecodeError:
                    continue
                if not self.keep_logs or self._log_path(record["key"]).exists():
                    records[record["key"]] = record
        return records

    def add(self, key: str, job, metrics: dict, log: dict, wall: float) -> dict:
        """Write one finished episode (its log, then its line); a Ctrl-C waits for both."""
        with _interrupt_after():
            return self._add(key, job, metrics, log, wall)

    def _add(self, key: str, job, metrics: dict, log: dict, wall: float) -> dict:
        env_id, case, seed = job
        if self.keep_logs:
            tmp = self.logs / f"{key}.tmp.npz"
            np.savez_compressed(tmp, **log)
            os.replace(tmp, self._log_path(key))
        record = jsonable(
            {"key": key, **identity(env_id, case, seed), "metrics": metrics, "wall_s": wall}
        )
        with self.lines.open("a") as f:
            f.write(json.dumps(record) + "\n")
        return record

    def log(self, key: str) -> dict:
        with np.load(self._log_path(key)) as data:
            return {k: data[k] for k in data.files}

    def _log_path(self, key: str) -> Path:
        return self.logs / f"{key}.npz"


def _record(env_id: str, case: dict, seed: int, metrics: dict, wall: float) -> dict:
    """An episode's record in results.json (an agent's also says what it was trained on)."""
    record = {
        **identity(env_id, case, seed),
        "metrics": metrics,
        "paper": case.get("paper", {}),
        "wall_s": wall,
    }
    if "agent" in case:
        record["agent"] = case["agent"].get("name")
        record["wrapper"] = case["agent"]["wrapper"]
        if not case["agent"].get("random"):
            record["trained_on"] = case.get("trained_on")
    return record


def score_policy(
    act,
    env_id: str,
    wrapper: str = "none",
    baseline: str | None = None,
    wrapper_kwargs: dict | None = None,
    *,
    name: str = "agent",
    quick: bool = True,
    seeds: int | None = None,
    conditions=None,
    scenarios=None,
    baselines=None,
    observation_space=None,
    action_space=None,
) -> list[dict]:
    """Score any callable ``act(obs) -> action`` as ``--policy`` scores a model: on every
    evaluation case of ``env_id`` (both regimes unless ``conditions``, e.g. ``["ideal"]``) it
    can act on, beside the analytic baselines and the random policy, in this process.

    ``act`` sees the observation of ``env_id`` inside ``wrapper`` (none | gains | impedance;
    gains drives ``baseline``; ``wrapper_kwargs`` to its constructor). ``seeds``: seeds 0..N-1
    instead of each case's; ``scenarios``: only these; ``baselines``: only these analytic rows
    (``[]``: none, and no normalised score);
    ``observation_space``/``action_space``: where given, cases whose spaces differ are skipped.
    Returns the records (as in results.json: the analytic baselines', "policy:random"'s and
    "policy:<name>"'s; the agent's with ``"normalized_score"``)."""
    if wrapper not in WRAPPER_NAMES:
        raise ValueError(f"unknown wrapper {wrapper!r}; expected one of {WRAPPER_NAMES}")
    if wrapper == "gains" and baseline is None:
        raise ValueError("wrapper 'gains' needs baseline=NAME (the law whose gains it sets)")
    if not callable(act):
        raise ValueError(f"act must be a callable obs -> action, got {type(act).__name__}")
    if name == "random":
        raise ValueError("the name 'random' is the random policy's; pass another name")
    if env_id not in contactgym.env_ids():
        raise ValueError(f"unknown env {env_id!r}; registered: {contactgym.env_ids()}")
    if conditions is not None and (not conditions or set(conditions) - set(REGIMES)):
        raise ValueError(f"conditions must be a list of {REGIMES}, got {conditions!r}")
    if seeds is not None and seeds < 1:
        raise ValueError("seeds must be >= 1")
    if scenarios is not None and not list(scenarios):
        raise ValueError("scenarios must name at least one scenario (None: every one)")
    base = base_id(env_id)
    args = argparse.Namespace(
        env=[base] + ([hardware_id(base)] if hardware_id(base) else []),
        conditions=list(conditions) if conditions is not None else None,
        quick=quick,
        seeds=seeds,
        scenario=list(scenarios) if scenarios is not None else None,
        baseline=None,
        robustness=False,
    )
    agent = {
        "name": name,
        "wrapper": wrapper,
        "baseline": baseline,
        "wrapper_kwargs": dict(wrapper_kwargs or {}),
        "trained_on": env_id,
        "run": None,
    }
    spaces = None
    if observation_space is not None and action_space is not None:
        spaces = (observation_space, action_space)
    analytic = [j for j in plan(args) if baselines is None or j[1]["baseline"] in baselines]
    jobs = ordered(analytic + policy_jobs(args, agent, spaces))
    records = []
    settings = [setting_key(env_id_, case) for env_id_, case, _ in jobs]
    for env_id_, case, seed in jobs:
        if case.get("agent") is agent:
            metrics, _, _, wall = _agent_episode(env_id_, case, seed, act)
        else:
            metrics, _, _, wall = run_episode(env_id_, case, seed)
        records.append(_record(env_id_, case, seed, metrics, wall))
    attach_scores(records, normalized_scores(records, settings))
    return records


def main(argv=None) -> int:
    args = parse_args(argv)
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    jobs = plan(args)
    if args.agent is not None:
        model = _loaded(args.agent)[0]
        spaces = (model.observation_space, model.action_space)
        jobs = ordered(
            jobs + training_jobs(args, args.agent) + policy_jobs(args, args.agent, spaces)
        )
        if not any(is_policy(case["baseline"]) for _, case, _ in jobs):
            print(f"the agent {args.policy} can act on no case of the selection", file=sys.stderr)
            return 1
    if not jobs:
        print("nothing to run: no evaluation case matches the selection", file=sys.stderr)
        return 1
    keys = [job_key(*job) for job in jobs]
    if len(set(keys)) != len(keys):
        raise ValueError("two evaluation cases of the selection are identical")
    store = _Store(out, keep_logs=not args.no_plots, resume=args.resume)
    done = {k: r for k, r in store.done().items() if k in set(keys)}
    todo = [(key, job) for key, job in zip(keys, jobs, strict=True) if key not in done]
    if args.resume:
        print(f"resuming: {len(done)} of {len(jobs)} episodes already done", file=sys.stderr)
    if todo:
        todo_jobs = [job for _, job in todo]
        if args.ray:
            from contactgym.integrations import init_ray

            try:
                ray = init_ray(args.address)
            except ImportError as e:
                print(f"error: {e}", file=sys.stderr)
                return 2
            finished = _ray_tasks(todo_jobs, ray)
        elif args.workers > 1:
            finished = _processes(todo_jobs, args.workers)
        else:
            finished = _serial(todo_jobs)
        progress = Progress("evaluate", len(jobs), "episodes", initial=len(done))
        last = ""  # the episode that finished last, as progress shows it

        def note():
            return last

        try:
            for i, (metrics, _, log, wall) in finished:
                key, job = todo[i]
                done[key] = record = store.add(key, job, metrics, log, wall)
                name = record["env"].partition("/")[2]
                last = f"{name} {record['scenario']} {record['baseline']}"
                progress.update(len(done), note)
        except KeyboardInterrupt:
            finished.close()
            progress.close()
            print(
                f"\ninterrupted: {len(done)} of {len(jobs)} episodes are in "
                f"{store.lines}; run again with --resume to finish",
                file=sys.stderr,
            )
            return 130
        progress.close(note)

    # every record goes through its JSON line, so a resumed run writes what a fresh one does
    records, runs = [], defaultdict(list)
    for (env_id, case, seed), key in zip(jobs, keys, strict=True):
        r = done[key]
        metrics = from_jsonable(r["metrics"])
        record = _record(env_id, case, seed, metrics, r["wall_s"])
        if args.robustness:
            record.update(
                robustness=case["robustness"],
                metric=case["metric"],
                metric_label=case.get("metric_label", case["metric"]),
            )
        records.append(record)
        if not args.no_plots and not args.robustness and "agent" not in case:
            runs[env_id].append((case, seed, metrics, store.log(key)))
    scores = normalized_scores(records, [setting_key(env_id, case) for env_id, case, _ in jobs])
    attach_scores(records, scores)
    name = "robustness" if args.robustness else "results"
    (out / f"{name}.json").write_text(json.dumps(jsonable(records), indent=1))
    plots = []
    if args.robustness:
        table = robustness_table(records)
        if not args.no_plots:
            plots = robustness_plots(records, out)
        header = (
            "# contactgym robustness of the baselines\n\n"
            "Each env's main metric on its main scenario, ideal profile plus the force-sensor "
            "noise std and contact friction of the cell (constructor arguments), seed 0. "
            "Produced by `python -m baselines.evaluate --robustness`.\n"
        )
    else:
        table = markdown_table(records) + score_table(scores)
        for env_id, env_runs in runs.items():
            where = out / "hardware" if env_id in HARDWARE_IDS else out
            plots += make_plots(base_id(env_id), env_runs, where)
        header = (
            f"# contactgym baseline evaluation ({'quick' if args.quick else 'full'} set)\n\n"
            "Our figures (mean ± std over seeds) next to the papers' reported figures, in the "
            "ideal regime and under the papers' hardware conditions (conditions column). "
            f"Produced by `python -m baselines.evaluate{'' if args.quick else ' --full'}`.\n"
        )
    links = "".join(f"\n![{Path(p).name}]({Path(p).relative_to(out)})\n" for p in plots)
    (out / f"{name}.md").write_text(header + table + links)
    print(table)
    print(
        f"wrote {out / (name + '.json')}, {out / (name + '.md')} and {len(plots)} plots in {out}/"
    )
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
