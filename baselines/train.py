"""Train a stable-baselines3 agent on a contactgym env and score it against the analytic baselines.

    python -m baselines.train --env ID [--wrapper none|gains|impedance] [--baseline NAME]
        --algo ppo|sac|dqn --timesteps N --seed S --out DIR
        [--reset-options JSON] [--env-kwargs JSON] [--eval-episodes K] [--compare NAME ...]
        [--tensorboard] [--progress auto|bar|lines|none]

(``contactgym-train`` is the same command.) Hyperparameters come from
``baselines/hyperparams/<algo>.yml`` in rl-zoo3's format (one entry per env id with ``policy``,
``n_timesteps``, ``n_envs``, optional ``env_wrapper`` and the algorithm's keyword arguments), so
rl-zoo3 users can reuse them. The run writes to DIR: ``model.zip`` (with ``vecnormalize.pkl``
where the entry normalises), ``checkpoints/`` (each with its VecNormalize statistics),
``monitor*.csv``, ``training_curve.png``, and ``eval.json`` with the trained agent's episode
metrics next to the analytic baselines' on the same seeds and reset options (the same metrics as
``baselines.evaluate``; the environment parameters of each evaluation episode, such as
Impact-v0's drawn wall, apart under ``episode_params``).

Progress of both phases, training and the final evaluation: a tqdm bar when stdout is a
terminal, otherwise a line on stdout every 10 % or 30 s (steps or episodes, elapsed time, ETA,
the recent episode reward), so logs show it.

From Python, ``run(config)`` trains and evaluates from a dict of the command's options
(``{"env": ..., "algo": ..., "timesteps": ..., "env_kwargs": {...}}``, names as the
attributes of :func:`parse_args`'s result) or from that namespace, and returns the ``eval.json``
record; ``main(argv)`` is the command line.

Needs the ``rl`` extra (stable-baselines3, torch, tensorboard).
"""

from __future__ import annotations

import argparse
import ast
import json
import sys
import time
from collections.abc import Mapping
from pathlib import Path

import gymnasium as gym
import numpy as np
import yaml

import contactgym
from baselines.evaluate import jsonable
from contactgym.wrappers import FixedResetOptions, GainSchedule, ImpedanceSwitch

HYPERPARAMS = Path(__file__).resolve().parent / "hyperparams"
ALGOS = ("ppo", "sac", "dqn")
ZOO_KEYS = (
    "n_timesteps",
    "policy",
    "n_envs",
    "env_wrapper",
    "normalize",
    "frame_stack",
    "callback",
    "vec_env_wrapper",
    "env_kwargs",
)
PROGRESS = ("auto", "bar", "lines", "none")
#: options given as JSON on the command line (dicts in ``run``'s config)
JSON_OPTIONS = ("reset_options", "env_kwargs", "hyperparams", "wrapper_kwargs")


def parse_dict_call(text: str) -> dict:
    """rl-zoo3 writes keyword dicts as "dict(a=1, b=[2])"; parse that without eval."""
    expr = ast.parse(text, mode="eval").body
    if not (isinstance(expr, ast.Call) and getattr(expr.func, "id", "") == "dict"):
        raise ValueError(f"expected dict(...), got {text!r}")
    return {kw.arg: ast.literal_eval(kw.value) for kw in expr.keywords}


def load_hyperparams(algo: str, env_id: str, overrides: dict | None = None) -> dict:
    """The file's entry for ``env_id`` (or ``default``), updated with ``overrides``."""
    table = yaml.safe_load((HYPERPARAMS / f"{algo}.yml").read_text()) or {}
    params = {**dict(table.get(env_id) or table.get("default") or {}), **(overrides or {})}
    if isinstance(params.get("policy_kwargs"), str):
        params["policy_kwargs"] = parse_dict_call(params["policy_kwargs"])
    return params


#: the wrappers an ``env_wrapper`` entry may name, and their --wrapper names
WRAPPERS = {
    "contactgym.wrappers.GainSchedule": "gains",
    "contactgym.wrappers.ImpedanceSwitch": "impedance",
}


def file_wrapper(entry) -> tuple[str, dict]:
    """(--wrapper name, keyword arguments) of a hyperparameter entry's ``env_wrapper`` in
    rl-zoo3's forms: a class path, ``{path: {kwargs}}``, or a list of one of these."""
    if entry is None:
        return "none", {}
    if isinstance(entry, list):
        if len(entry) != 1:
            raise ValueError(f"env_wrapper: baselines.train applies one wrapper, got {entry!r}")
        entry = entry[0]
    path, kwargs = next(iter(entry.items())) if isinstance(entry, dict) else (entry, {})
    if path not in WRAPPERS:
        raise ValueError(f"env_wrapper {path!r} is not one of {sorted(WRAPPERS)}")
    return WRAPPERS[path], dict(kwargs or {})


def wrap(env, wrapper: str, baseline: str | None, wrapper_kwargs: dict | None = None):
    kwargs = dict(wrapper_kwargs or {})
    if wrapper == "none":
        return env
    if wrapper == "gains":
        if baseline is None:
            raise SystemExit("--wrapper gains needs --baseline NAME")
        return GainSchedule(env, baseline, **kwargs)
    if wrapper == "impedance":
        return ImpedanceSwitch(env, **kwargs)
    raise SystemExit(f"unknown wrapper {wrapper!r}")


def make_env_fn(
    env_id, wrapper, baseline, reset_options, env_kwargs, monitor_file=None, wrapper_kwargs=None
):
    def _make():
        from stable_baselines3.common.monitor import Monitor

        env = gym.make(env_id, **(env_kwargs or {}))
        if reset_options:
            env = FixedResetOptions(env, reset_options)
        env = wrap(env, wrapper, baseline, wrapper_kwargs)
        return Monitor(env, monitor_file, info_keywords=())

    return _make


# ----------------------------------------------------------------------------------- progress
def _clock(seconds: float) -> str:
    m, s = divmod(int(round(seconds)), 60)
    h, m = divmod(m, 60)
    return f"{h}:{m:02d}:{s:02d}" if h else f"{m}:{s:02d}"


class Progress:
    """Progress of one phase towards ``total`` units.

    ``mode`` "bar": a tqdm bar on stderr; "lines": a plain line on stdout whenever another
    ``every_pct`` % is done or ``every_s`` seconds have passed, and one at the end; "none":
    nothing; "auto": "bar" when stdout is a terminal, else "lines". :meth:`update` takes the
    absolute amount done (``fractional``: shown to 0.1) and an optional callable giving a note
    (called only when shown).
    """

    def __init__(
        self,
        phase: str,
        total: int,
        unit: str,
        mode: str = "auto",
        fractional: bool = False,
        every_pct: float = 10.0,
        every_s: float = 30.0,
    ):
        if mode not in PROGRESS:
            raise ValueError(f"progress mode must be one of {PROGRESS}, got {mode!r}")
        if mode == "auto":
            mode = "bar" if sys.stdout.isatty() else "lines"
        self.phase, self.total, self.unit = phase, total, unit
        self.fmt = (lambda n: f"{n:.1f}".removesuffix(".0")) if fractional else "{:,}".format
        self.every, self.every_s = total * every_pct / 100.0, every_s
        self.start = self._last_t = time.perf_counter()
        self.done = self._last_done = 0
        self._bar = None
        if mode == "bar":
            try:
                from tqdm import tqdm
            except ImportError:  # no tqdm: fall back on lines
                mode = "lines"
            else:
                fmt = "{l_bar}{bar}| {n:.1f}/{total} [{elapsed}<{remaining}{postfix}]"
                self._bar = tqdm(
                    total=total,
                    desc=phase,
                    unit=unit,
                    dynamic_ncols=True,
                    bar_format=fmt if fractional else None,
                )
        self.mode = mode

    def update(self, done, note=None) -> None:
        done = min(done, self.total)
        if self._bar is not None:
            self._bar.update(done - self.done)
            now = time.perf_counter()
            if note is not None and now - self._last_t >= 1.0:
                self._bar.set_postfix_str(note(), refresh=False)
                self._last_t = now
        elif self.mode == "lines":
            now = time.perf_counter()
            if done - self._last_done >= self.every or now - self._last_t >= self.every_s:
                self._line(done, now, note)
        self.done = done

    def _line(self, done, now, note) -> None:
        elapsed = now - self.start
        pct = 100.0 * done / self.total if self.total else 100.0
        eta = elapsed * (self.total - done) / done if done > 0 else float("nan")
        text = (
            f"[{self.phase}] {self.fmt(done)}/{self.fmt(self.total)} {self.unit} ({pct:.0f}%), "
            f"elapsed {_clock(elapsed)}, ETA {_clock(eta) if np.isfinite(eta) else '?'}"
        )
        print(text + (f", {note()}" if note is not None else ""), flush=True)
        self._last_done, self._last_t = done, now

    def close(self, note=None) -> float:
        """Finish the phase; returns its wall time in seconds."""
        now = time.perf_counter()
        if self._bar is not None:
            if note is not None:
                self._bar.set_postfix_str(note(), refresh=False)
            self._bar.close()
        elif self.mode == "lines" and self.done != self._last_done:
            self._line(self.done, now, note)
        return now - self.start


def _training_callback(progress: Progress):
    """An SB3 callback feeding ``progress`` with the steps done and the recent episode reward."""
    from stable_baselines3.common.callbacks import BaseCallback

    class ProgressCallback(BaseCallback):
        def _on_step(self) -> bool:
            progress.update(self.num_timesteps, self.note)
            return True

        def note(self) -> str:
            episodes = list(self.model.ep_info_buffer or [])[-10:]
            if not episodes:
                return "no episode finished yet"
            mean = np.mean([e["r"] for e in episodes])
            return f"episode reward {mean:.4g} (mean of last {len(episodes)})"

    return ProgressCallback()


# --------------------------------------------------------------------------------- evaluation
def _run_episode(env, act, seed: int, on_reset=None, tick=None) -> tuple[dict, dict]:
    """One seeded episode: (episode_metrics, episode_params). ``on_reset(seed)`` runs after the
    reset (a baseline's own reset); ``tick(fraction)`` gets the episode's progress each step."""
    obs, _ = env.reset(seed=seed)
    if on_reset is not None:
        on_reset(seed)
    base = env.unwrapped
    length = base.episode_length() if tick is not None else None
    while True:
        obs, _, terminated, truncated, info = env.step(act(obs))
        if terminated or truncated:
            return info.get("episode_metrics", {}), info.get("episode_params", {})
        if length:
            tick(base.episode_step / length)


def episode_metrics(env, act, seed: int) -> dict:
    """The episode metrics of one seeded episode of ``act`` on ``env``."""
    return _run_episode(env, act, seed)[0]


def summarise(runs: list[dict], exclude=()) -> dict:
    """Mean (median where a value is not finite) of each numeric metric over ``runs``; bools as
    fractions; keys in ``exclude`` (environment parameters) left out."""
    keys = dict.fromkeys(k for r in runs for k in r if k not in exclude)
    out = {}
    for k in keys:
        vals = [r[k] for r in runs if k in r]
        if all(isinstance(v, (bool, np.bool_)) for v in vals):
            out[k] = float(np.mean(vals))
        elif all(isinstance(v, (int, float, np.integer, np.floating)) for v in vals):
            arr = np.asarray(vals, float)
            out[k] = float(np.mean(arr)) if np.all(np.isfinite(arr)) else float(np.median(arr))
    return out


def _evaluate(args, wrapper, baseline, wrapper_kwargs, model, obs_filter, seeds) -> dict:
    """The agent and the analytic baselines on the same seeds and options, with progress."""
    if args.compare is not None:
        compare = list(args.compare)
    elif wrapper == "impedance":
        compare = ["fixed", "mass_switching"]
    else:
        compare = [baseline or contactgym.list_baselines(args.env)[0]]
    total = len(seeds) * (1 + len(compare))
    progress = Progress("evaluate", total, "episodes", args.progress, fractional=True)
    state = {"done": 0, "now": ""}  # episodes done, the episode running

    def note():
        return state["now"]

    def tick(fraction):
        progress.update(state["done"] + min(fraction, 1.0), note)

    def make(wrapped: bool):
        env = gym.make(args.env, **args.env_kwargs)
        if args.reset_options:
            env = FixedResetOptions(env, args.reset_options)
        return wrap(env, wrapper, baseline, wrapper_kwargs) if wrapped else env

    def act(obs):
        return model.predict(obs_filter(obs), deterministic=True)[0]

    episodes, params, longest = {}, [], 0
    for name in ["agent", *compare]:
        env = make(wrapped=name == "agent")
        if name == "agent":
            policy, on_reset = act, None
        else:
            policy = contactgym.make_baseline(env, name)
            on_reset = policy.reset
        runs = []
        for seed in seeds:
            state["now"] = f"{name}, seed {seed}"
            metrics, p = _run_episode(env, policy, seed, on_reset, tick)
            runs.append(metrics)
            if name == "agent":
                params.append(p)
            longest = max(longest, env.unwrapped.episode_length() or 0)
            state["done"] += 1
            progress.update(state["done"], note)
        env.close()
        episodes[name] = runs
    wall = progress.close()
    exclude = {k for p in params for k in p}  # environment parameters, not metrics
    agent = episodes.pop("agent")
    return {
        "agent": summarise(agent, exclude),
        "agent_episodes": agent,
        "analytic": {n: summarise(r, exclude) for n, r in episodes.items()},
        "episode_params": params,
        "eval_episode_steps": longest,
        "eval_wall_s": wall,
    }


def plot_curve(out: Path) -> str | None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    rows = []
    for f in sorted(out.glob("monitor*.csv")):
        lines = f.read_text().splitlines()[2:]
        rows += [tuple(float(x) for x in ln.split(",")[:3]) for ln in lines if ln]
    if not rows:
        return None
    rows.sort(key=lambda r: r[2])
    r, length, t = np.array(rows).T
    steps = np.cumsum(length)
    fig, ax = plt.subplots(figsize=(6, 3.5))
    ax.plot(steps, r, ".", alpha=0.3, label="episode return")
    k = max(1, len(r) // 20)
    if len(r) >= k:
        ax.plot(steps[k - 1 :], np.convolve(r, np.ones(k) / k, mode="valid"), label=f"mean of {k}")
    ax.set_xlabel("environment steps")
    ax.set_ylabel("return")
    ax.legend()
    fig.tight_layout()
    path = out / "training_curve.png"
    fig.savefig(path, dpi=120)
    plt.close(fig)
    return str(path)


# ------------------------------------------------------------------------------------ options
def build_parser() -> argparse.ArgumentParser:
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("--env", required=True)
    p.add_argument(
        "--wrapper",
        choices=("none", "gains", "impedance"),
        default=None,
        help="default: the hyperparameter file's env_wrapper, else none",
    )
    p.add_argument("--baseline", default=None, help="baseline driven by --wrapper gains")
    p.add_argument("--algo", choices=ALGOS, required=True)
    p.add_argument("--timesteps", type=int, default=None, help="default: n_timesteps of the file")
    p.add_argument("--seed", type=int, default=0)
    p.add_argument("--out", default="runs/train")
    p.add_argument("--reset-options", default="{}", help="JSON dict passed to every reset")
    p.add_argument(
        "--env-kwargs",
        default="{}",
        help="JSON dict passed to gymnasium.make (max_episode_steps included)",
    )
    p.add_argument("--eval-episodes", type=int, default=5)
    p.add_argument(
        "--compare",
        nargs="*",
        default=None,
        help="analytic baselines to score on the same seeds (default: the driven baseline, "
        "fixed and mass_switching with the impedance wrapper, else the env's first baseline)",
    )
    p.add_argument(
        "--wrapper-kwargs", default="{}", help="JSON dict passed to the wrapper's constructor"
    )
    p.add_argument(
        "--hyperparams", default="{}", help="JSON dict overriding the hyperparameter file's entry"
    )
    p.add_argument("--tensorboard", action="store_true", help="write TensorBoard logs to DIR/tb")
    p.add_argument(
        "--progress",
        choices=PROGRESS,
        default="auto",
        help="a bar, plain lines every 10%% or 30 s, or nothing (auto: a bar on a terminal, "
        "else lines)",
    )
    p.add_argument("--no-progress", action="store_true", help="same as --progress none")
    return p


def _check(args, error) -> argparse.Namespace:
    """Validate and decode ``args`` in place; ``error(message)`` reports a bad value."""
    if args.env not in contactgym.env_ids():
        error(f"unknown env {args.env!r}; registered: {contactgym.env_ids()}")
    if args.algo not in ALGOS:
        error(f"unknown algo {args.algo!r}; expected one of {ALGOS}")
    for name in JSON_OPTIONS:
        value = getattr(args, name)
        if isinstance(value, str):
            try:
                value = json.loads(value)
            except json.JSONDecodeError as e:
                error(f"--{name.replace('_', '-')} must be JSON: {e}")
        if not isinstance(value, dict):
            error(f"--{name.replace('_', '-')} must be a JSON dict, got {value!r}")
        setattr(args, name, value)
    if args.timesteps is not None and args.timesteps < 1:
        error("--timesteps must be >= 1")
    if args.eval_episodes < 0:
        error("--eval-episodes must be >= 0")
    if args.no_progress:
        args.progress = "none"
    if args.progress not in PROGRESS:
        error(f"progress must be one of {PROGRESS}, got {args.progress!r}")
    return args


def parse_args(argv):
    p = build_parser()
    return _check(p.parse_args(argv), p.error)


def config_args(config: Mapping) -> argparse.Namespace:
    """The namespace :func:`parse_args` would give for a dict of options (``env`` and ``algo``
    required; the others default as on the command line); bad options raise ``ValueError``."""
    missing = {"env", "algo"} - set(config)
    if missing:
        raise ValueError(f"config needs {sorted(missing)}")
    args = build_parser().parse_args(["--env", str(config["env"]), "--algo", "ppo"])
    unknown = set(config) - set(vars(args))
    if unknown:
        raise ValueError(f"unknown options {sorted(unknown)}; valid: {sorted(vars(args))}")
    for k, v in config.items():
        setattr(args, k, v)

    def error(message):
        raise ValueError(message)

    return _check(args, error)


# ---------------------------------------------------------------------------------------- run
def run(config) -> dict:
    """One training run and its final evaluation; returns the ``eval.json`` record.

    ``config``: the namespace :func:`parse_args` returns, or a dict of the same options (see
    :func:`config_args`). Everything is written to ``config["out"]`` as by the command.
    """
    args = config if isinstance(config, argparse.Namespace) else config_args(config)
    import stable_baselines3 as sb3
    import torch

    # small networks: one thread avoids oversubscribing a laptop's cores (and is faster here)
    torch.set_num_threads(1)
    from stable_baselines3.common.callbacks import CallbackList, CheckpointCallback
    from stable_baselines3.common.vec_env import DummyVecEnv, SubprocVecEnv, VecNormalize

    if args.tensorboard:
        try:
            import tensorboard  # noqa: F401
        except ImportError:
            raise SystemExit(
                "--tensorboard needs the tensorboard package (in the rl extra: "
                "pip install 'contactgym[rl]')"
            ) from None
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    params = load_hyperparams(args.algo, args.env, args.hyperparams)
    timesteps = args.timesteps or int(params.get("n_timesteps", 10_000))
    policy = params.get("policy", "MultiInputPolicy")
    n_envs = int(params.get("n_envs", 1))
    wrapper, wrapper_kwargs = file_wrapper(params.get("env_wrapper"))
    if args.wrapper not in (None, wrapper):  # another wrapper than the file's: not its kwargs
        wrapper, wrapper_kwargs = args.wrapper, {}
    wrapper_kwargs.update(args.wrapper_kwargs)
    file_baseline = wrapper_kwargs.pop("baseline", None)  # never also passed as a kwarg
    baseline = args.baseline or file_baseline or params.get("baseline")
    algo_kwargs = {k: v for k, v in params.items() if k not in ZOO_KEYS + ("baseline",)}
    fns = [
        make_env_fn(
            args.env,
            wrapper,
            baseline,
            args.reset_options,
            args.env_kwargs,
            str(out / f"monitor{i}"),
            wrapper_kwargs,
        )
        for i in range(n_envs)
    ]
    vec = (
        SubprocVecEnv(fns, start_method="spawn")
        if params.get("vec_env") == "subproc"
        else DummyVecEnv(fns)
    )
    algo_kwargs.pop("vec_env", None)
    vec.seed(args.seed)
    normalize = params.get("normalize", False)
    if normalize:
        # rl-zoo3: true, or "dict(norm_obs=..., norm_reward=...)"
        kwargs = {"norm_obs": True, "norm_reward": False}
        if isinstance(normalize, str):
            kwargs = parse_dict_call(normalize)
        vec = VecNormalize(vec, **kwargs)
    cls = {"ppo": sb3.PPO, "sac": sb3.SAC, "dqn": sb3.DQN}[args.algo]
    model = cls(
        policy,
        vec,
        seed=args.seed,
        verbose=0,
        tensorboard_log=str(out / "tb") if args.tensorboard else None,
        **algo_kwargs,
    )
    print(
        f"training {args.algo} on {args.env} (wrapper {wrapper}) for {timesteps:,} steps, "
        f"then evaluating {args.eval_episodes} episode(s) per policy; writing to {out}",
        flush=True,
    )
    progress = Progress("train", timesteps, "steps", args.progress)
    callback = _training_callback(progress)
    checkpoint = CheckpointCallback(
        save_freq=max(1, timesteps // (4 * n_envs)),
        save_path=str(out / "checkpoints"),
        name_prefix=args.algo,
        save_vecnormalize=True,  # each checkpoint with the VecNormalize statistics it needs
    )
    model.learn(total_timesteps=timesteps, callback=CallbackList([checkpoint, callback]))
    train_s = progress.close(callback.note)
    model.save(out / "model")

    def obs_filter(obs):
        return obs

    if normalize:
        vec.save(str(out / "vecnormalize.pkl"))
        vec.training = False
        obs_filter = vec.normalize_obs
    vec.close()

    # final evaluation: the agent and the analytic baselines on the same seeds and options
    seeds = [10_000 + i for i in range(args.eval_episodes)]
    scores = (
        _evaluate(args, wrapper, baseline, wrapper_kwargs, model, obs_filter, seeds)
        if seeds
        else {"agent": {}, "agent_episodes": [], "analytic": {}, "episode_params": []}
    )
    result = {
        "wrapper_kwargs": wrapper_kwargs,
        "env": args.env,
        "algo": args.algo,
        "wrapper": wrapper,
        "baseline": baseline,
        "seed": args.seed,
        "timesteps": timesteps,
        "train_wall_s": train_s,
        "eval_seeds": seeds,
        "reset_options": args.reset_options,
        **scores,
    }
    (out / "eval.json").write_text(json.dumps(jsonable(result), indent=1))
    return result


def report(result: dict, out: Path) -> list[str]:
    """The run's summary for a person: the comparison table (metrics only) and the curve."""
    analytic = result["analytic"]
    lines = [
        f"{result['algo']} on {result['env']} (wrapper {result['wrapper']}), "
        f"{result['timesteps']:,} steps in {result['train_wall_s']:.0f} s"
    ]
    if result["agent"]:
        lines.append(f"{'metric':28s} {'agent':>12s} " + " ".join(f"{n:>14s}" for n in analytic))
        for k, v in result["agent"].items():
            row = " ".join(f"{analytic[n].get(k, float('nan')):14.4g}" for n in analytic)
            lines.append(f"{k:28s} {v:12.4g} {row}")
    curve = plot_curve(out)
    if curve:
        lines.append(f"wrote {out / 'eval.json'} and {curve}")
    else:
        length = result.get("eval_episode_steps")
        lines.append(
            f"wrote {out / 'eval.json'}; no training curve: no training episode finished in "
            f"{result['timesteps']:,} steps"
            + (f" (an evaluation episode lasted up to {length:,} control steps)" if length else "")
        )
    return lines


def main(argv=None) -> int:
    args = parse_args(argv)
    result = run(args)
    print("\n".join(report(result, Path(args.out))))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
