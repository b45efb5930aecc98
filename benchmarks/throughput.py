"""Throughput of every env against raw PyBullet stepping of the same scene.

    python -m benchmarks.throughput [--env ID ...] [--steps N] [--json FILE]

For each env, measured in one run side by side:
  (a) env steps/s, physics steps/s and real-time factor with random actions;
  (b) the same with the env's first analytic baseline in the loop;
  (c) raw stepping of the same scene with the same settings: ``stepSimulation`` plus the same
      torque command (the World's pre-step callbacks), nothing else;
the overhead ratios (env wall time per physics step) / (raw wall time per physics step),
AsyncVectorEnv with 2 workers vs 1, env creation time (make + first reset) and resident memory
per env. Timings depend on the machine: the JSON names it.
"""

from __future__ import annotations

import argparse
import json
import os
import platform
import resource
import time
from functools import partial

import gymnasium as gym
import numpy as np

import contactgym


def _rss_mb() -> float:
    with open("/proc/self/statm") as f:
        return int(f.read().split()[1]) * os.sysconf("SC_PAGE_SIZE") / 2**20


def _run(env, steps: int, act) -> float:
    """Wall seconds for ``steps`` control steps, the action's computation included (resetting at
    episode ends; resets are not timed)."""
    obs, _ = env.reset(seed=0)
    total = 0.0
    done = 0
    while done < steps:
        t0 = time.perf_counter()
        obs, _, term, trunc, _ = env.step(act(obs))
        total += time.perf_counter() - t0
        done += 1
        if term or trunc:
            obs, _ = env.reset()
            if hasattr(act, "reset"):
                act.reset()
    return total


def _raw(env, physics_steps: int) -> float:
    world = env.unwrapped.world
    t0 = time.perf_counter()
    world.step(physics_steps)
    return time.perf_counter() - t0


class _BaselineAct:
    def __init__(self, env, name):
        self.env = env
        self.policy = contactgym.make_baseline(env, name)

    def reset(self):
        self.policy.reset(seed=0)

    def __call__(self, obs):
        return self.policy(obs)


def _vector_rate(env_id: str, n: int, steps: int) -> float:
    vec = gym.vector.AsyncVectorEnv(
        [partial(gym.make, f"contactgym:{env_id}")] * n, context="spawn"
    )
    try:
        vec.reset(seed=0)
        rng = np.random.default_rng(0)
        actions = [
            np.stack([vec.single_action_space.sample() for _ in range(n)]) for _ in range(16)
        ]
        del rng
        t0 = time.perf_counter()
        for i in range(steps):
            vec.step(actions[i % 16])
        return n * steps / (time.perf_counter() - t0)
    finally:
        vec.close()


def measure(env_id: str, steps: int, vector: bool = True) -> dict:
    t0 = time.perf_counter()
    env = gym.make(env_id)
    env.reset(seed=0)
    make_s = time.perf_counter() - t0
    settings = env.unwrapped.settings
    spc = settings.steps_per_control
    env.action_space.seed(0)
    # random actions drawn in advance: Box.sample costs more than a physics step
    actions = [env.action_space.sample() for _ in range(256)]
    counter = iter(range(10**12))
    random_wall = _run(env, steps, lambda obs: actions[next(counter) % 256])
    baselines = contactgym.list_baselines(env_id)
    base_act = _BaselineAct(env, baselines[0])
    env.reset(seed=0)
    base_act.reset()
    baseline_wall = _run(env, steps, base_act)
    env.reset(seed=0)
    raw_wall = _raw(env, steps * spc)
    env.close()

    rss0 = _rss_mb()
    envs = [gym.make(env_id) for _ in range(5)]
    for e in envs:
        e.reset(seed=0)
    rss_mb = (_rss_mb() - rss0) / 5
    for e in envs:
        e.close()

    physics = steps * spc
    sim_time = physics * settings.dt
    record = {
        "env": env_id,
        "baseline": baselines[0],
        "control_dt": settings.control_dt,
        "physics_dt": settings.dt,
        "env_steps_per_s": steps / random_wall,
        "physics_steps_per_s": physics / random_wall,
        "realtime_factor": sim_time / random_wall,
        "baseline_env_steps_per_s": steps / baseline_wall,
        "baseline_realtime_factor": sim_time / baseline_wall,
        "raw_physics_steps_per_s": physics / raw_wall,
        "overhead_ratio_random": (random_wall / physics) / (raw_wall / physics),
        "overhead_ratio_baseline": (baseline_wall / physics) / (raw_wall / physics),
        "make_s": make_s,
        "rss_mb": rss_mb,
    }
    if vector:
        vsteps = max(200, steps // 4)
        one = _vector_rate(env_id, 1, vsteps)
        two = _vector_rate(env_id, 2, vsteps)
        record["vector_speedup_2"] = two / one
    else:
        record["vector_speedup_2"] = float("nan")
    return record


def main(argv=None) -> int:
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("--env", nargs="+", default=None)
    p.add_argument("--steps", type=int, default=2000, help="env steps per measurement")
    p.add_argument("--json", default=None, help="write the records to this file")
    p.add_argument("--no-vector", action="store_true", help="skip the AsyncVectorEnv check")
    args = p.parse_args(argv)
    ids = args.env or contactgym.env_ids()
    machine = (
        f"{platform.machine()} {os.cpu_count()} cores, {platform.python_version()}, "
        f"peak RSS {resource.getrusage(resource.RUSAGE_SELF).ru_maxrss // 1024} MB"
    )
    records = []
    print(f"machine: {machine}")
    print(
        f"{'env':34s} {'steps/s':>9s} {'phys/s':>9s} {'RTF':>7s} {'ovh rnd':>8s} "
        f"{'ovh base':>8s} {'vec x2':>7s} {'make s':>7s} {'MB':>6s}"
    )
    for env_id in ids:
        r = measure(env_id, args.steps, vector=not args.no_vector)
        r["machine"] = machine
        records.append(r)
        print(
            f"{env_id:34s} {r['env_steps_per_s']:9.0f} {r['physics_steps_per_s']:9.0f} "
            f"{r['realtime_factor']:7.1f} {r['overhead_ratio_random']:8.2f} "
            f"{r['overhead_ratio_baseline']:8.2f} {r['vector_speedup_2']:7.2f} "
            f"{r['make_s']:7.3f} {r['rss_mb']:6.1f}"
        )
    if args.json:
        with open(args.json, "w") as f:
            json.dump(records, f, indent=1)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
