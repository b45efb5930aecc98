"""The learning results the README reports: learned policies against the analytic baselines.

    python -m baselines.rl_report [--experiment NAME ...] [--seeds 0 1 2] [--out results/rl]
                                  [--timesteps-scale X]

Experiments (each run trains with ``baselines.train`` within the stated wall-time budget):

- ``impact_switching``: ``Impact-v0`` + ``ImpedanceSwitch`` (Discrete M_min/M_max, each decision
  held for 10 control periods = 100 us, where the analytic law decides every 10 us), DQN, on
  randomised walls (K_e log-uniform in [1e4, 1e6] N/m); scored on peak force and settling time
  against law (37) (``mass_switching``) and ``fixed``.
- ``surface_gains``: ``SurfaceTracking-v0`` + ``GainSchedule`` over the four PID gains of
  ``pid_local`` (k_p, k_v, k_i, k_F), PPO, on ``"random"`` surfaces; scored on force and position
  errors against the tuned fixed gains.

Writes ``OUT/<experiment>/seed<k>/`` (the train outputs), ``OUT/rl_results.json``,
``OUT/<experiment>.md``/``.json`` (mean and spread over seeds), ``OUT/rl_results.md`` (the index
of every experiment run so far) and ``OUT/<experiment>_curves.png``.
"""

from __future__ import annotations

import argparse
import json
from pathlib import Path

import numpy as np

from baselines import train
from baselines.evaluate import jsonable

EXPERIMENTS = {
    "impact_switching": {
        "args": [
            "--env",
            "contactgym/Impact-v0",
            "--wrapper",
            "impedance",
            "--algo",
            "dqn",
            "--env-kwargs",
            '{"duration": 0.05}',
            "--reset-options",
            '{"randomize": true}',
            "--wrapper-kwargs",
            '{"decision_period": 10}',
            "--compare",
            "fixed",
            "mass_switching",
        ],
        "timesteps": 100_000,
        "eval_episodes": 10,
        "metrics": ["peak_force_N", "settling_time_ms", "overshoot_pct", "contact_losses"],
        "budget_s": 600,
    },
    "surface_gains": {
        "args": [
            "--env",
            "contactgym/SurfaceTracking-v0",
            "--wrapper",
            "gains",
            "--baseline",
            "pid_local",
            "--algo",
            "ppo",
            "--reset-options",
            '{"scenario": "random"}',
            "--wrapper-kwargs",
            json.dumps(
                {
                    "gains": ["kp", "kv", "ki", "kF"],
                    "ranges": {
                        "kp": [500.0, 4000.0],
                        "kv": [10.0, 60.0],
                        "ki": [2000.0, 30000.0],
                        "kF": [2.0, 50.0],
                    },
                }
            ),
            "--compare",
            "pid_local",
        ],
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
    ax.set_xlabel("environment steps")
    ax.set_ylabel("episode return (moving mean)")
    ax.set_title(name)
    ax.legend()
    fig.tight_layout()
    path = out / f"{name}_curves.png"
    fig.savefig(path, dpi=120)
    plt.close(fig)
    return str(path)


def main(argv=None) -> int:
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument(
        "--experiment", nargs="+", choices=sorted(EXPERIMENTS), default=sorted(EXPERIMENTS)
    )
    p.add_argument("--seeds", nargs="+", type=int, default=[0, 1, 2])
    p.add_argument("--out", default="results/rl")
    p.add_argument(
        "--timesteps-scale",
        type=float,
        default=1.0,
        help="scale every experiment's training steps (e.g. 0.1 for a smoke run)",
    )
    args = p.parse_args(argv)
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    summary = {}
    lines = [
        "# Learning against the analytic baselines",
        "",
        "Produced by `python -m baselines.rl_report`; mean ± std over training seeds, each "
        "seed scored on the same evaluation episodes as the analytic baselines.",
        "",
    ]
    for name in args.experiment:
        exp = EXPERIMENTS[name]
        steps = max(1000, int(exp["timesteps"] * args.timesteps_scale))
        results, dirs = [], []
        for seed in args.seeds:
            run = out / name / f"seed{seed}"
            train.main(
                exp["args"]
                + [
                    "--timesteps",
                    str(steps),
                    "--seed",
                    str(seed),
                    "--out",
                    str(run),
                    "--eval-episodes",
                    str(exp["eval_episodes"]),
                    "--no-progress",
                ]
            )
            results.append(json.loads((run / "eval.json").read_text()))
            dirs.append(run)
        curve = plot_curves(name, dirs, out)
        walls = [r["train_wall_s"] for r in results]
        lines += [
            f"## {name}",
            "",
            f"`{' '.join(exp['args'])}`, {steps} steps per seed, seeds {args.seeds}; "
            f"training wall time {min(walls):.0f}-{max(walls):.0f} s per run (budget "
            f"{exp['budget_s']} s) on this machine.",
            "",
            "| policy | " + " | ".join(exp["metrics"]) + " |",
            "|---|" + "---|" * len(exp["metrics"]),
        ]
        rows = {"learned": [r["agent"] for r in results]}
        for base in results[0]["analytic"]:
            rows[base] = [r["analytic"][base] for r in results]
        for label, runs in rows.items():
            cells = [_stats([m.get(k) for m in runs]) for k in exp["metrics"]]
            lines.append(f"| {label} | " + " | ".join(cells) + " |")
        if curve:
            lines += ["", f"![{name} training curves]({Path(curve).name})"]
        lines.append("")
        summary[name] = {
            "timesteps": steps,
            "seeds": args.seeds,
            "train_wall_s": walls,
            "rows": rows,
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
    parts += [
        (out / f"{n}.md").read_text() for n in sorted(EXPERIMENTS) if (out / f"{n}.md").exists()
    ]
    (out / "rl_results.md").write_text("\n".join(parts))
    print("\n".join(lines))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
