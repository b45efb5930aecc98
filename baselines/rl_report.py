"""The learning results the README reports: learned policies against the analytic baselines.

    python -m baselines.rl_report [--experiment NAME ...] [--seeds 0 1 2] [--out results/rl]
                                  [--timesteps-scale X] [--eval-episodes N] [--resume]

Every run trains with ``baselines.train`` within the stated wall-time budget (at most 15
minutes per seed on a 2-core laptop) and is then scored with ``baselines.evaluate --policy
RUN/model.zip --scenario training``: the run's own held-out evaluation episodes (seeds 10000,
10001, ...; drawn conditions), beside the analytic baselines it was compared with and the random
policy, with the normalised score (0 = random, 100 = the best analytic baseline, on the env's
primary metric). The experiments (default: the three in the hardware regime):

- ``hardware_impact_switching``: ``ImpactHardware-v0`` (paper 003's velocity, acceleration and
  force-sensor noise, K_e drawn per episode) + ``ImpedanceSwitch`` (M_min / M_max, each decision
  held 10 control periods = 100 us, 0.02 per mass switch), DQN, against ``fixed``, law (37)
  (``mass_switching``) and the readjusting law; primary metric the peak force.
- ``hardware_surface_gains``: ``SurfaceTrackingHardware-v0`` on plane60 (the thesis's E1, under
  drawn noise, friction and sensor offset) + ``GainSchedule(relative=True)`` over factors of
  pid_local's hardware gains (k_p, k_v, k_i, k_F), each decision held 10 control periods, PPO,
  against the tuned fixed gains; primary metric the max position error (E1's figure).
- ``hardware_cooperative_gains``: ``CooperativeGraspHardware-v0`` on the circle at a fifth of
  its time (encoder quantisation, force-sensor noise and offsets, box mass and pad friction
  drawn per episode) + ``GainSchedule(relative=True)`` over factors of the observer law's
  force-filter noise target (which sets the cut-off of the force low-pass in front of (21)) and
  K_F, each decision held 10 control periods (90 ms), PPO, against ``observer`` and ``numdiff``;
  primary metric the force RMS error. Why this env: the low-pass a hardware implementation puts
  in front of the force loop is a compromise fixed at design time between the noise it removes
  and the lag it adds inside the loop, sized for the rated noise; the load changes along the
  circle and the box and friction change per episode.
- ``impact_switching``, ``surface_gains``: the same two tasks in the ideal regime (kept for
  reference).

Writes ``OUT/<experiment>/seed<k>/`` (the train outputs, and ``score/`` with the evaluation's
records), ``OUT/<experiment>.md``/``.json`` (mean and spread over seeds), ``OUT/rl_results.md``
(the index of every experiment run so far) and ``OUT/<experiment>_curves.png``. ``--resume``
keeps a seed's finished training (its ``eval.json`` with the same steps) and scoring.
"""

from __future__ import annotations

import argparse
import json
from pathlib import Path

import numpy as np

from baselines import evaluate, train
from baselines.evaluate import jsonable


def _args(env, algo, wrapper, compare, baseline=None, **options) -> list[str]:
    """The ``baselines.train`` command line of an experiment: its env id, algorithm, wrapper
    (and the baseline a gains wrapper drives), the analytic baselines it is compared with, and
    the JSON options (``env_kwargs``, ``reset_options``, ``wrapper_kwargs``)."""
    out = ["--env", env, "--wrapper", wrapper]
    out += ["--baseline", baseline] if baseline else []
    out += ["--algo", algo]
    for name in ("env_kwargs", "reset_options", "wrapper_kwargs"):
        if name in options:
            out += ["--" + name.replace("_", "-"), json.dumps(options[name])]
    return out + ["--compare", *compare]


#: the pid_local gains of the ideal-regime experiment and their absolute ranges
_SURFACE_RANGES = {"kp": [500.0, 4000.0], "kv": [10.0, 60.0], "ki": [2000.0, 30000.0]}
EXPERIMENTS = {
    "impact_switching": {
        "args": _args(
            "contactgym/Impact-v0",
            "dqn",
            "impedance",
            ["fixed", "mass_switching"],
            env_kwargs={"duration": 0.05},
            reset_options={"randomize": True},
            wrapper_kwargs={"decision_period": 10},
        ),
        "timesteps": 100_000,
        "eval_episodes": 10,
        "metrics": ["peak_force_N", "settling_time_ms", "overshoot_pct", "contact_losses"],
        "budget_s": 600,
    },
    "surface_gains": {
        "args": _args(
            "contactgym/SurfaceTracking-v0",
            "ppo",
            "gains",
            ["pid_local"],
            baseline="pid_local",
            reset_options={"scenario": "random"},
            wrapper_kwargs={
                "gains": ["kp", "kv", "ki", "kF"],
                "ranges": {**_SURFACE_RANGES, "kF": [2.0, 50.0]},
            },
        ),
        "timesteps": 90_000,
        "eval_episodes": 10,
        "metrics": [
            "force_err_rms_N",
            "force_err_final_N",
            "pos_err_max_mm",
            "pos_err_final_mm",
            "contact_losses",
        ],
        "budget_s": 600,
    },
}

HARDWARE_EXPERIMENTS = {
    "hardware_impact_switching": {
        "args": _args(
            "contactgym/ImpactHardware-v0",
            "dqn",
            "impedance",
            ["fixed", "mass_switching", "mass_switching_readjust"],
            env_kwargs={"duration": 0.05},
            reset_options={"randomize": True},
            wrapper_kwargs={"decision_period": 10, "change_penalty": 0.02},
        ),
        "timesteps": 100_000,
        "eval_episodes": 10,
        "metrics": ["peak_force_N", "settling_time_ms", "contact_losses", "switches"],
        "budget_s": 900,
    },
    "hardware_surface_gains": {
        "args": _args(
            "contactgym/SurfaceTrackingHardware-v0",
            "ppo",
            "gains",
            ["pid_local"],
            baseline="pid_local",
            reset_options={"scenario": "plane60", "randomize": True},
            wrapper_kwargs={
                "gains": ["kp", "kv", "ki", "kF"],
                "relative": True,
                "ranges": {"kp": [0.5, 2.0], "kv": [0.5, 2.0], "ki": [0.5, 2.0], "kF": [0.25, 4.0]},
                "decision_period": 10,
            },
        ),
        "timesteps": 60_000,
        "eval_episodes": 10,
        "metrics": ["pos_err_max_mm", "force_err_rms_N", "force_err_final_N", "contact_losses"],
        "budget_s": 900,
    },
    "hardware_cooperative_gains": {
        "args": _args(
            "contactgym/CooperativeGraspHardware-v0",
            "ppo",
            "gains",
            ["observer", "numdiff"],
            baseline="observer",
            env_kwargs={"schedule": "circle", "time_scale": 0.2},
            reset_options={"randomize": True},
            wrapper_kwargs={
                "gains": ["force_filter_noise", "K_F"],
                "relative": True,
                "ranges": {"force_filter_noise": [0.25, 4.0], "K_F": [0.5, 2.0]},
                "decision_period": 10,
            },
        ),
        "timesteps": 30_000,
        "eval_episodes": 10,
        "metrics": ["force_err_rms_N", "force_err_max_N", "cart_err_rms_mm", "dropped"],
        "budget_s": 900,
    },
}
EXPERIMENTS = {**HARDWARE_EXPERIMENTS, **EXPERIMENTS}


def _stats(values):
    arr = np.asarray([v for v in values if v is not None], float)
    if arr.size == 0:
        return "—"
    if not np.all(np.isfinite(arr)):
        return f"{np.median(arr):.4g} (median)"
    return f"{arr.mean():.4g} ± {arr.std():.2g}"


def plot_curves(name: str, runs: list[Path], out: Path) -> str | None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, ax = plt.subplots(figsize=(6, 3.5))
    drawn = False
    for run in runs:
        rows = []
        for f in sorted(run.glob("monitor*.csv")):
            rows += [
                tuple(float(x) for x in ln.split(",")[:2])
                for ln in f.read_text().splitlines()[2:]
                if ln
            ]
        if not rows:
            continue
        r, length = np.array(rows).T
        k = max(1, len(r) // 20)
        smooth = np.convolve(r, np.ones(k) / k, mode="valid")
        ax.plot(np.cumsum(length)[k - 1 :], smooth, label=run.name)
        drawn = True
    if not drawn:
        plt.close(fig)
        return None
    ax.set_xlabel("agent steps (decisions of the wrapped env)")
    ax.set_ylabel("episode return (moving mean)")
    ax.set_title(name)
    ax.legend()
    fig.tight_layout()
    path = out / f"{name}_curves.png"
    fig.savefig(path, dpi=120)
    plt.close(fig)
    return str(path)


def _trained(run: Path, steps: int) -> bool:
    """Whether ``run`` holds a finished training of ``steps`` steps (``--resume``)."""
    path = run / "eval.json"
    if not path.exists():
        return False
    try:
        return json.loads(path.read_text()).get("timesteps") == steps
    except json.JSONDecodeError:
        return False


def _score(run: Path, resume: bool) -> list[dict]:
    """The run's agent on its own held-out episodes, beside its analytic baselines and the
    random policy (``baselines.evaluate --policy RUN/model.zip --scenario training``): the
    records, the agent's with its normalised score."""
    out = run / "score"
    if not (resume and (out / "results.json").exists()):
        args = ["--policy", str(run / "model.zip"), "--name", "learned", "--scenario"]
        args += [evaluate.TRAINING_SCENARIO, "--no-plots", "--out", str(out)]
        if evaluate.main(args) != 0:
            raise RuntimeError(f"scoring {run} failed")
    return json.loads((out / "results.json").read_text())


def _rows(records: list[dict]) -> dict:
    """Per policy row ("learned", the analytic baselines, "random"): the mean of each metric
    over the evaluation episodes."""
    by = {}
    for r in records:
        name = r["baseline"].removeprefix(evaluate.POLICY_PREFIX)
        by.setdefault(name, []).append(evaluate.from_jsonable(r["metrics"]))
    out = {}
    for name, episodes in by.items():
        keys = {k for m in episodes for k in m}
        out[name] = {}
        for k in sorted(keys):
            vals = [m[k] for m in episodes if isinstance(m.get(k), (int, float))]
            if vals and len(vals) == len(episodes):
                out[name][k] = float(np.mean([float(v) for v in vals]))
    return out


def main(argv=None) -> int:
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument(
        "--experiment",
        nargs="+",
        choices=sorted(EXPERIMENTS),
        default=list(HARDWARE_EXPERIMENTS),
        help="default: the three hardware-regime experiments",
    )
    p.add_argument("--seeds", nargs="+", type=int, default=[0, 1, 2])
    p.add_argument("--out", default="results/rl")
    p.add_argument(
        "--timesteps-scale",
        type=float,
        default=1.0,
        help="scale every experiment's training steps (e.g. 0.1 for a smoke run)",
    )
    p.add_argument(
        "--eval-episodes", type=int, default=None, help="default: each experiment's own (10)"
    )
    p.add_argument(
        "--resume",
        action="store_true",
        help="keep the seeds already trained (same steps) and scored in OUT",
    )
    args = p.parse_args(argv)
    if args.eval_episodes is not None and args.eval_episodes < 1:
        p.error("--eval-episodes must be >= 1")
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    summary = {}
    lines = [
        "# Learning against the analytic baselines",
        "",
        "Produced by `python -m baselines.rl_report`; mean ± std over training seeds, each "
        "seed scored on the same held-out evaluation episodes as the analytic baselines and "
        "the random policy (`baselines.evaluate --policy RUN/model.zip --scenario training`). "
        "Normalised score: 0 = the random policy, 100 = the best analytic baseline, on the "
        "env's primary metric.",
        "",
    ]
    for name in args.experiment:
        exp = EXPERIMENTS[name]
        steps = max(1000, int(exp["timesteps"] * args.timesteps_scale))
        episodes = args.eval_episodes or exp["eval_episodes"]
        results, dirs, scores, rows = [], [], [], []
        for seed in args.seeds:
            run = out / name / f"seed{seed}"
            if not (args.resume and _trained(run, steps)):
                train.main(
                    exp["args"]
                    + ["--timesteps", str(steps), "--seed", str(seed), "--out", str(run)]
                    + ["--eval-episodes", str(episodes), "--no-progress"]
                )
            results.append(json.loads((run / "eval.json").read_text()))
            dirs.append(run)
            records = _score(run, args.resume)
            rows.append(_rows(records))
            agent = [r for r in records if r["baseline"] == evaluate.POLICY_PREFIX + "learned"]
            scores.append(agent[0].get("normalized_score", {}) if agent else {})
        curve = plot_curves(name, dirs, out)
        walls = [r["train_wall_s"] for r in results]
        metric = scores[0].get("metric") if scores else None
        values = [s.get("score") for s in scores]
        lines += [
            f"## {name}",
            "",
            f"`{' '.join(exp['args'])}`, {steps} steps per seed, seeds {args.seeds}, "
            f"{episodes} evaluation episodes per seed; training wall time "
            f"{min(walls):.0f}-{max(walls):.0f} s per run (budget {exp['budget_s']} s) on "
            "this machine.",
            "",
            "| policy | " + " | ".join(exp["metrics"]) + " |",
            "|---|" + "---|" * len(exp["metrics"]),
        ]
        names = ["learned", *results[0]["analytic"], "random"]
        table = {n: [r.get(n, {}) for r in rows] for n in names}
        for label, runs in table.items():
            cells = [_stats([m.get(k) for m in runs]) for k in exp["metrics"]]
            lines.append(f"| {label} | " + " | ".join(cells) + " |")
        per_seed = ", ".join("—" if v is None else f"{v:.4g}" for v in values)
        lines += [
            "",
            f"Normalised score of the learned policy on `{metric}` (per training seed): "
            f"{per_seed}; the best analytic baseline: "
            f"{scores[0].get('best_baseline') if scores else '—'}.",
        ]
        if curve:
            lines += ["", f"![{name} training curves]({Path(curve).name})"]
        lines.append("")
        summary[name] = {
            "timesteps": steps,
            "seeds": args.seeds,
            "eval_episodes": episodes,
            "train_wall_s": walls,
            "rows": table,
            "normalized_score": scores,
        }
    for name in args.experiment:
        (out / f"{name}.json").write_text(json.dumps(jsonable(summary[name]), indent=1))
    blocks = {
        name: "\n".join(lines[lines.index(f"## {name}") :]).split("\n## ")[0]
        for name in args.experiment
    }
    for name, block in blocks.items():
        (out / f"{name}.md").write_text(block + "\n")
    # the index gathers every experiment run so far (runs may be made separately)
    parts = [lines[0], "", lines[2], ""]
    parts += [(out / f"{n}.md").read_text() for n in EXPERIMENTS if (out / f"{n}.md").exists()]
    (out / "rl_results.md").write_text("\n".join(parts))
    print("\n".join(lines))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
