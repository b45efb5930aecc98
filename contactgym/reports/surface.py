"""Plots of SurfaceTracking-v0 runs in the style of the thesis's chapter-5 figures.

``plot(runs, out_dir)`` with ``runs`` a list of ``(case, seed, metrics, episode_log)``:
one figure per thesis scenario (position and orientation errors, lambda vs lambda_d, and for the
adaptive law the surface parameters theta^_S against the true ones, thesis Figs. 5.x), and one
figure of the metric distributions over the random surfaces per baseline.
"""

from __future__ import annotations

import os

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

_DIST_KEYS = ("pos_err_max_mm", "pos_err_final_mm", "force_err_final_N", "force_overshoot_pct")


def _episode_figure(case, seed, metrics, log, path):
    t = log["t"]
    adaptive = "theta_hat" in log
    fig, ax = plt.subplots(4 if adaptive else 3, 1, figsize=(7, 9 if adaptive else 7), sharex=True)
    ax[0].plot(t, 1e3 * log["pos_err"], label="|x - x_d| (true surface)")
    ax[0].set_ylabel("position error (mm)")
    ax[0].set_yscale("log")
    ax[1].plot(t, np.rad2deg(log["orient_err"]))
    ax[1].set_ylabel("orientation error (deg)")
    ax[2].plot(t, log["lam"], label="lambda")
    ax[2].plot(t, log["lam_d"], "--", label="lambda_d")
    ax[2].set_ylabel("normal force (N)")
    ax[2].legend(loc="best")
    if adaptive:
        th, tt = log["theta_hat"], log["t_theta"]
        for i in range(th.shape[1]):
            (line,) = ax[3].plot(tt, th[:, i], label=f"theta^_{i + 1}")
            ax[3].axhline(log["theta_true"][i], color=line.get_color(), ls=":")
        ax[3].set_ylabel("surface parameters")
        ax[3].legend(loc="best")
    ax[-1].set_xlabel("t (s)")
    m = metrics
    fig.suptitle(
        f"{case['scenario']} / {case['baseline']} (seed {seed}): max {m['pos_err_max_mm']:.3g} mm,"
        f" final {m['pos_err_final_mm']:.3g} mm, force err {m['force_err_final_N']:.3g} N,"
        f" overshoot {m['force_overshoot_pct']:.3g} %",
        fontsize=9,
    )
    fig.tight_layout()
    fig.savefig(path, dpi=90)
    plt.close(fig)


def _distribution_figure(rows, path):
    baselines = sorted({r[0]["baseline"] for r in rows})
    fig, ax = plt.subplots(1, len(_DIST_KEYS), figsize=(3.2 * len(_DIST_KEYS), 3.5))
    for k, key in enumerate(_DIST_KEYS):
        data = [[r[2][key] for r in rows if r[0]["baseline"] == b] for b in baselines]
        ax[k].boxplot(data)
        ax[k].set_xticks(range(1, len(baselines) + 1), baselines)
        ax[k].set_title(key, fontsize=9)
    fig.suptitle(f"random surfaces ({len(rows)} episodes)")
    fig.tight_layout()
    fig.savefig(path, dpi=90)
    plt.close(fig)


def plot(runs, out_dir) -> list[str]:
    """Write the PNGs for ``runs`` into ``out_dir``; returns their paths."""
    os.makedirs(out_dir, exist_ok=True)
    paths = []
    random_rows = []
    for case, seed, metrics, log in runs:
        if case["scenario"] == "random":
            random_rows.append((case, seed, metrics, log))
            if seed != 0:
                continue
        name = f"surface_{case['scenario']}_{case['baseline']}_s{seed}.png"
        path = os.path.join(out_dir, name)
        _episode_figure(case, seed, metrics, log, path)
        paths.append(path)
    if random_rows:
        path = os.path.join(out_dir, "surface_random_distribution.png")
        _distribution_figure(random_rows, path)
        paths.append(path)
    return paths
