"""The baseline evaluation (the main job): every (env, scenario, baseline) on the papers' scenarios.

    python -m baselines.evaluate [--env ID ...] [--baseline NAME ...] [--scenario NAME ...]
                                 [--seeds N] [--quick | --full] [--out DIR] [--no-plots]
                                 [--workers N | --ray [--address HOST:PORT]] [--resume]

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
    """One seeded episode of a case's baseline; returns (metrics, the environment parameters
    ``info["episode_params"]`` where the env draws some, episode_log, wall seconds)."""
    start = time.perf_counter()
    env = gym.make(env_id, **case.get("env_kwargs", {}))
    try:
        obs, _ = env.reset(seed=seed, options=case.get("reset_options") or None)
        policy = contactgym.make_baseline(env, case["baseline"], **case.get("gains", {}))
        policy.reset(seed=seed)
        while True:
            obs, _, terminated, truncated, info = env.step(policy(obs))
            if terminated or truncated:
                break
        log = getattr(env.unwrapped, "episode_log", None)
        log = {k: np.array(v) for k, v in log.items()} if log else {}
        metrics, params = info.get("episode_metrics", {}), info.get("episode_params", {})
        return metrics, params, log, time.perf_counter() - start
    finally:
        env.close()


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


def parse_args(argv):
    p = argparse.ArgumentParser(
        description="Evaluate the analytic baselines on the papers' "
        "scenarios and print our figures next to the papers'."
    )
    p.add_argument("--env", nargs="+", default=None, help="env ids (default: all registered)")
    p.add_argument("--baseline", nargs="+", default=None, help="only these baselines")
    p.add_argument("--scenario", nargs="+", default=None, help="only these scenarios")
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


def main(argv=None) -> int:
    args = parse_args(argv)
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    jobs = plan(args)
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
        record = {
            **identity(env_id, case, seed),
            "metrics": metrics,
            "paper": case.get("paper", {}),
            "wall_s": r["wall_s"],
        }
        if args.robustness:
            record.update(
                robustness=case["robustness"],
                metric=case["metric"],
                metric_label=case.get("metric_label", case["metric"]),
            )
        records.append(record)
        if not args.no_plots and not args.robustness:
            runs[env_id].append((case, seed, metrics, store.log(key)))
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
        table = markdown_table(records)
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
