"""Train a stable-baselines3 agent on a contactgym env and score it against the analytic baselines.

    python -m baselines.train --env ID [--wrapper none|gains|impedance] [--baseline NAME]
        --algo ppo|sac|dqn --timesteps N --seed S --out DIR
        [--reset-options JSON] [--eval-episodes K] [--compare NAME ...] [--tensorboard]

Hyperparameters come from ``baselines/hyperparams/<algo>.yml`` in rl-zoo3's format (one entry
per env id with ``policy``, ``n_timesteps``, ``n_envs``, optional ``env_wrapper`` and the
algorithm's keyword arguments), so rl-zoo3 users can reuse them. The run writes to DIR:
``model.zip``, ``checkpoints/``, ``monitor*.csv``, ``training_curve.png``, and ``eval.json`` with
the trained agent's episode metrics next to the analytic baselines' on the same seeds and reset
options (the same metrics as ``baselines.evaluate``).

Needs the ``rl`` extra (stable-baselines3, torch).
"""

from __future__ import annotations

import argparse
import ast
import json
import sys
import time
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


def episode_metrics(env, act, seed: int) -> dict:
    obs, _ = env.reset(seed=seed)
    while True:
        obs, _, terminated, truncated, info = env.step(act(obs))
        if terminated or truncated:
            return info.get("episode_metrics", {})


def summarise(runs: list[dict]) -> dict:
    keys = dict.fromkeys(k for r in runs for k in r)
    out = {}
    for k in keys:
        vals = [r[k] for r in runs if k in r]
        if all(isinstance(v, (bool, np.bool_)) for v in vals):
            out[k] = float(np.mean(vals))
        elif all(isinstance(v, (int, float, np.integer, np.floating)) for v in vals):
            arr = np.asarray(vals, float)
            out[k] = float(np.mean(arr)) if np.all(np.isfinite(arr)) else float(np.median(arr))
    return out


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


def parse_args(argv):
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
    p.add_argument("--env-kwargs", default="{}", help="JSON dict passed to gymnasium.make")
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
    p.add_argument("--tensorboard", action="store_true", help="write TensorBoard logs")
    p.add_argument("--no-progress", action="store_true")
    args = p.parse_args(argv)
    if args.env not in contactgym.env_ids():
        p.error(f"unknown env {args.env!r}; registered: {contactgym.env_ids()}")
    try:
        args.reset_options = json.loads(args.reset_options)
        args.env_kwargs = json.loads(args.env_kwargs)
        args.hyperparams = json.loads(args.hyperparams)
        args.wrapper_kwargs = json.loads(args.wrapper_kwargs)
    except json.JSONDecodeError as e:
        p.error(f"--reset-options/--env-kwargs/--hyperparams must be JSON: {e}")
    if args.timesteps is not None and args.timesteps < 1:
        p.error("--timesteps must be >= 1")
    return args


def main(argv=None) -> int:
    args = parse_args(argv)
    import stable_baselines3 as sb3
    import torch

    # small networks: one thread avoids oversubscribing a laptop's cores (and is faster here)
    torch.set_num_threads(1)
    from stable_baselines3.common.callbacks import CheckpointCallback
    from stable_baselines3.common.vec_env import DummyVecEnv, SubprocVecEnv, VecNormalize

    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    params = load_hyperparams(args.algo, args.env, args.hyperparams)
    timesteps = args.timesteps or int(params.get("n_timesteps", 10_000))
    policy = params.get("policy", "MultiInputPolicy")
    n_envs = int(params.get("n_envs", 1))
    wrapper = args.wrapper or {
        "contactgym.wrappers.ImpedanceSwitch": "impedance",
        "contactgym.wrappers.GainSchedule": "gains",
    }.get(params.get("env_wrapper"), "none")
    baseline = args.baseline or params.get("baseline")
    algo_kwargs = {k: v for k, v in params.items() if k not in ZOO_KEYS + ("baseline",)}
    fns = [
        make_env_fn(
            args.env,
            wrapper,
            baseline,
            args.reset_options,
            args.env_kwargs,
            str(out / f"monitor{i}"),
            args.wrapper_kwargs,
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
    start = time.perf_counter()
    checkpoint = CheckpointCallback(
        save_freq=max(1, timesteps // (4 * n_envs)),
        save_path=str(out / "checkpoints"),
        name_prefix=args.algo,
    )
    model.learn(
        total_timesteps=timesteps,
        callback=checkpoint,
        progress_bar=not args.no_progress and sys.stderr.isatty(),
    )
    train_s = time.perf_counter() - start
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
    env = wrap(
        FixedResetOptions(gym.make(args.env, **args.env_kwargs), args.reset_options)
        if args.reset_options
        else gym.make(args.env, **args.env_kwargs),
        wrapper,
        baseline,
        args.wrapper_kwargs,
    )
    agent = [
        episode_metrics(env, lambda o: model.predict(obs_filter(o), deterministic=True)[0], s)
        for s in seeds
    ]
    env.close()
    if args.compare is not None:
        compare = args.compare
    elif wrapper == "impedance":
        compare = ["fixed", "mass_switching"]
    else:
        compare = [baseline or contactgym.list_baselines(args.env)[0]]
    analytic = {}
    for name in compare:
        base_env = gym.make(args.env, **args.env_kwargs)
        if args.reset_options:
            base_env = FixedResetOptions(base_env, args.reset_options)
        pol = contactgym.make_baseline(base_env, name)
        runs = []
        for s in seeds:
            obs, _ = base_env.reset(seed=s)
            pol.reset(seed=s)
            while True:
                obs, _, term, trunc, info = base_env.step(pol(obs))
                if term or trunc:
                    runs.append(info.get("episode_metrics", {}))
                    break
        base_env.close()
        analytic[name] = summarise(runs)
    result = {
        "wrapper_kwargs": args.wrapper_kwargs,
        "env": args.env,
        "algo": args.algo,
        "wrapper": wrapper,
        "baseline": baseline,
        "seed": args.seed,
        "timesteps": timesteps,
        "train_wall_s": train_s,
        "eval_seeds": seeds,
        "reset_options": args.reset_options,
        "agent": summarise(agent),
        "agent_episodes": agent,
        "analytic": analytic,
    }
    (out / "eval.json").write_text(json.dumps(jsonable(result), indent=1))
    curve = plot_curve(out)
    keys = list(result["agent"])
    print(f"{args.algo} on {args.env} (wrapper {wrapper}), {timesteps} steps in {train_s:.0f} s")
    print(f"{'metric':28s} {'agent':>12s} " + " ".join(f"{n:>14s}" for n in analytic))
    for k in keys:
        row = " ".join(f"{analytic[n].get(k, float('nan')):14.4g}" for n in analytic)
        print(f"{k:28s} {result['agent'][k]:12.4g} {row}")
    print(f"wrote {out / 'eval.json'}" + (f" and {curve}" if curve else ""))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
