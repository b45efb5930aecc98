"""Train a stable-baselines3 agent on a contactgym env and score it against the analytic baselines.

    python -m baselines.train --env ID [--wrapper none|gains|impedance] [--baseline NAME]
        --algo ppo|sac|dqn --timesteps N --seed S --out DIR
        [--reset-options JSON] [--env-kwargs JSON] [--eval-episodes K] [--compare NAME ...]
        [--tensorboard] [--progress auto|bar|lines|none]

(``contactgym-train`` is the same command.) Hyperparameters come from
``baselines/hyperparams/<algo>.yml`` in rl-zoo3's format (one entry per env id with ``policy``,
``n_timesteps``, ``n_envs``, optional ``env_wrapper`` and the algorithm's keyword arguments), so
rl-zoo3 users can reuse them. The run writes to DIR: ``config.json`` first (env, algo, wrapper,
driven baseline, wrapper kwargs, env kwargs, reset options, seed, whether it normalises, the
evaluation seeds and compared baselines: what ``python -m baselines.evaluate --policy
DIR/model.zip`` reads to score the agent on the benchmark), ``model.zip`` (with
``vecnormalize.pkl`` where the entry normalises), ``checkpoints/`` (each with its VecNormalize
statistics), ``monitor*.csv``, ``training_curve.png``, and ``eval.json`` with the trained
agent's episode metrics next to the analytic baselines' on the same seeds and reset options (the
same metrics as ``baselines.evaluate``; the environment parameters of each evaluation episode,
such as Impact-v0's drawn wall, apart under ``episode_params``).

The final evaluation resets with the seeds ``EVAL_SEED`` (10000), 10001, ...: held-out
episodes, the same for every run. Progress of both phases, training and the final evaluation: a
tqdm bar when stdout is a terminal, otherwise a line on stdout every 10 % or 30 s (steps or
episodes, elapsed time, ETA, the recent episode reward), so logs show it.

From Python, ``run(config, callbacks=[...])`` trains and evaluates from a dict of the command's
options (``{"env": ..., "algo": ..., "timesteps": ..., "env_kwargs": {...}}``, names as the
attributes of :func:`parse_args`'s result), from that namespace or from the :class:`Setup`
that :func:`resolve` makes of either (the hyperparameter file's entry applied: the wrapper, its
kwargs, the baseline, the timesteps), with extra stable-baselines3 callbacks for training, and
returns the ``eval.json`` record; ``main(argv)`` is the command line.

Needs the ``rl`` extra (stable-baselines3, torch, tensorboard).
"""

from __future__ import annotations

import argparse
import ast
import json
from collections.abc import Mapping
from dataclasses import dataclass
from pathlib import Path

import gymnasium as gym
import numpy as np
import yaml

import contactgym
from baselines.evaluate import jsonable
from baselines.progress import PROGRESS, Progress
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
#: first seed of the final evaluation: the agent's held-out episodes are EVAL_SEED, EVAL_SEED + 1..
EVAL_SEED = 10_000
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
        return GainSchedule(env, baseline, **kwargs)
    if wrapper == "impedance":
        return ImpedanceSwitch(env, **kwargs)
    raise ValueError(f"unknown wrapper {wrapper!r}; expected none, gains or impedance")


def make_env(
    env_id: str,
    env_kwargs: dict | None = None,
    reset_options: dict | None = None,
    wrapper: str = "none",
    baseline: str | None = None,
    wrapper_kwargs: dict | None = None,
):
    """The env an agent acts in: ``gymnasium.make(env_id, **env_kwargs)``, every reset with
    ``reset_options``, inside ``wrapper`` (none | gains | impedance; gains drives ``baseline``)."""
    env = gym.make(env_id, **(env_kwargs or {}))
    if reset_options:
        env = FixedResetOptions(env, reset_options)
    return wrap(env, wrapper, baseline, wrapper_kwargs)


def agent_act(model, normalize=None):
    """The deterministic action of the stable-baselines3 ``model`` for an observation;
    ``normalize`` (a ``VecNormalize``'s ``normalize_obs``) is applied to it first."""

    def act(obs):
        return model.predict(normalize(obs) if normalize else obs, deterministic=True)[0]

    return act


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
def run_episode(env, act, seed: int, on_reset=None, tick=None) -> tuple[dict, dict]:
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


def score(episodes: list[tuple[dict, dict]]) -> dict:
    """:func:`summarise` of ``(episode_metrics, episode_params)`` pairs (what
    :func:`run_episode` returns): the metrics without the environment parameters (Impact-v0's
    metrics carry copies of its wall's ``K_e``, ``B_e``, ``v0``)."""
    return summarise([m for m, _ in episodes], {k for _, p in episodes for k in p})


def compared(setup: Setup) -> list[str]:
    """The analytic baselines a run scores its agent beside: ``--compare``, else the driven
    baseline, fixed and mass_switching with the impedance wrapper, else the env's first."""
    if setup.args.compare is not None:
        return list(setup.args.compare)
    if setup.wrapper == "impedance":
        return ["fixed", "mass_switching"]
    return [setup.baseline or contactgym.list_baselines(setup.args.env)[0]]


def _evaluate(setup: Setup, act, seeds: list[int]) -> dict:
    """The agent (``act``) and the analytic baselines on the same seeds and options, with
    progress."""
    args = setup.args
    compare = compared(setup)
    total = len(seeds) * (1 + len(compare))
    progress = Progress("evaluate", total, "episodes", args.progress, fractional=True)
    state = {"done": 0, "now": ""}  # episodes done, the episode running

    def note():
        return state["now"]

    def tick(fraction):
        progress.update(state["done"] + min(fraction, 1.0), note)

    episodes, longest = {}, 0
    for name in ["agent", *compare]:
        env = setup.make_env(wrapped=name == "agent")
        if name == "agent":
            policy, on_reset = act, None
        else:
            policy = contactgym.make_baseline(env, name)
            on_reset = policy.reset
        runs = []
        for seed in seeds:
            state["now"] = f"{name}, seed {seed}"
            runs.append(run_episode(env, policy, seed, on_reset, tick))
            longest = max(longest, env.unwrapped.episode_length() or 0)
            state["done"] += 1
            progress.update(state["done"], note)
        env.close()
        episodes[name] = runs
    wall = progress.close()
    agent = episodes.pop("agent")
    return {
        "agent": score(agent),
        "agent_episodes": [m for m, _ in agent],
        "analytic": {n: score(r) for n, r in episodes.items()},
        "episode_params": [p for _, p in agent],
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
    path = out / "training_curve.png"
    if not rows:  # no episode finished: no curve (nor an earlier run's)
        path.unlink(missing_ok=True)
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
@dataclass(frozen=True)
class Setup:
    """A run's options (``args``, as :func:`parse_args` returns them) with the hyperparameter
    file's entry applied: what :func:`run` trains and evaluates. ``params``: the file's entry
    with ``--hyperparams`` over it; ``wrapper``, ``wrapper_kwargs``, ``baseline`` and
    ``timesteps``: the options', else the entry's."""

    args: argparse.Namespace
    params: dict
    timesteps: int
    wrapper: str
    wrapper_kwargs: dict
    baseline: str | None

    def make_env(self, wrapped: bool = True):
        """The run's env (its env kwargs and reset options); ``wrapped``: inside the run's
        wrapper, the env the agent acts in (else the bare env an analytic baseline drives)."""
        a = self.args
        if not wrapped:
            return make_env(a.env, a.env_kwargs, a.reset_options)
        return make_env(
            a.env, a.env_kwargs, a.reset_options, self.wrapper, self.baseline, self.wrapper_kwargs
        )


def resolve(config) -> Setup:
    """``config`` (the namespace :func:`parse_args` returns, or a dict of the same options, see
    :func:`config_args`) with its hyperparameter file's entry applied. Raises ``ValueError``
    where the options or the entry cannot make a run (a gains wrapper without a baseline)."""
    args = config if isinstance(config, argparse.Namespace) else config_args(config)
    params = load_hyperparams(args.algo, args.env, args.hyperparams)
    wrapper, wrapper_kwargs = file_wrapper(params.get("env_wrapper"))
    if args.wrapper not in (None, wrapper):  # another wrapper than the file's: not its kwargs
        wrapper, wrapper_kwargs = args.wrapper, {}
    wrapper_kwargs.update(args.wrapper_kwargs)
    file_baseline = wrapper_kwargs.pop("baseline", None)  # never also passed as a kwarg
    baseline = args.baseline or file_baseline or params.get("baseline")
    if wrapper == "gains" and baseline is None:
        raise ValueError("--wrapper gains needs --baseline NAME (the law whose gains it sets)")
    timesteps = args.timesteps or int(params.get("n_timesteps", 10_000))
    return Setup(args, params, timesteps, wrapper, wrapper_kwargs, baseline)


def run(config, callbacks=()) -> dict:
    """One training run and its final evaluation; returns the ``eval.json`` record.

    Args:
        config: the namespace :func:`parse_args` returns, a dict of the same options (see
            :func:`config_args`), or the :class:`Setup` :func:`resolve` makes of either.
            Everything is written to its ``out`` folder as by the command.
        callbacks: more stable-baselines3 callbacks (``BaseCallback`` instances) for training,
            called after the run's own (checkpoints, progress).
    """
    setup = config if isinstance(config, Setup) else resolve(config)
    args, params, timesteps = setup.args, setup.params, setup.timesteps
    import stable_baselines3 as sb3
    import torch

    # small networks: one thread avoids oversubscribing a laptop's cores (and is faster here)
    torch.set_num_threads(1)
    from stable_baselines3.common.callbacks import CallbackList, CheckpointCallback
    from stable_baselines3.common.monitor import Monitor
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
    seeds = [EVAL_SEED + i for i in range(args.eval_episodes)]
    normalize = params.get("normalize", False)
    # what `python -m baselines.evaluate --policy DIR/model.zip` reads to rebuild the agent's env
    config = {
        "env": args.env,
        "algo": args.algo,
        "wrapper": setup.wrapper,
        "baseline": setup.baseline,
        "wrapper_kwargs": setup.wrapper_kwargs,
        "env_kwargs": args.env_kwargs,
        "reset_options": args.reset_options,
        "seed": args.seed,
        "timesteps": timesteps,
        "normalize": bool(normalize),
        "eval_seeds": seeds,
        "compare": compared(setup),
    }
    (out / "config.json").write_text(json.dumps(jsonable(config), indent=1))
    policy = params.get("policy", "MultiInputPolicy")
    n_envs = int(params.get("n_envs", 1))
    algo_kwargs = {k: v for k, v in params.items() if k not in ZOO_KEYS + ("baseline", "vec_env")}

    def monitored(i):
        return lambda: Monitor(setup.make_env(), str(out / f"monitor{i}"), info_keywords=())

    fns = [monitored(i) for i in range(n_envs)]
    vec = (
        SubprocVecEnv(fns, start_method="spawn")
        if params.get("vec_env") == "subproc"
        else DummyVecEnv(fns)
    )
    vec.seed(args.seed)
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
        f"training {args.algo} on {args.env} (wrapper {setup.wrapper}) for {timesteps:,} steps, "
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
    model.learn(
        total_timesteps=timesteps, callback=CallbackList([checkpoint, callback, *callbacks])
    )
    train_s = progress.close(callback.note)
    model.save(out / "model")
    if normalize:
        vec.save(str(out / "vecnormalize.pkl"))
        vec.training = False
    vec.close()
    plot_curve(out)

    # final evaluation: the agent and the analytic baselines on the same seeds and options
    act = agent_act(model, vec.normalize_obs if normalize else None)
    scores = (
        _evaluate(setup, act, seeds)
        if seeds
        else {"agent": {}, "agent_episodes": [], "analytic": {}, "episode_params": []}
    )
    result = {
        "wrapper_kwargs": setup.wrapper_kwargs,
        "env": args.env,
        "algo": args.algo,
        "wrapper": setup.wrapper,
        "baseline": setup.baseline,
        "seed": args.seed,
        "timesteps": timesteps,
        "train_wall_s": train_s,
        "eval_seeds": seeds,
        "reset_options": args.reset_options,
        "env_kwargs": args.env_kwargs,
        "normalize": bool(normalize),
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
    curve = out / "training_curve.png"  # run() plots it where a training episode finished
    if curve.exists():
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
    try:
        setup = resolve(args)
    except ValueError as e:  # the options and the hyperparameter file's entry do not fit
        build_parser().error(str(e))
    result = run(setup)
    print("\n".join(report(result, Path(args.out))))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
