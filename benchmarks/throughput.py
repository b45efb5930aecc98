"""Throughput of every env against raw PyBullet stepping of the same scene.

    python -m benchmarks.throughput [--env ID ... | --all] [--steps N] [--json FILE]
    python -m benchmarks.throughput --markdown FILE [--before FILE]   (README table from JSON)
    python -m benchmarks.throughput --env ID --profile [--baseline]   (the hot path, cProfile)
    python -m benchmarks.throughput [--env ID ...] --breakdown [--baseline]   (us per part)

The default ids are the six envs' own (the targets are theirs); ``--all`` adds the
``*Hardware-v0`` ids, the same envs with the papers' sensing, whose extra sensing work is
overhead too.

For each env, measured in one run side by side:
  (a) env steps/s, physics steps/s and real-time factor with random actions;
  (b) the same with the env's first analytic baseline in the loop;
  (c) raw stepping of the same scene with the same settings: ``stepSimulation`` plus the same
      torque command, nothing else. The torques every robot sent before every physics step in
      (a) and in (b) are recorded in an untimed pass and replayed from the same reset states
      with plain ``setJointMotorControlArray`` + ``stepSimulation`` calls, so the raw stepping
      goes through the same contacts as the env did (a pressed contact costs more than free
      flight); each ratio divides by the raw time of its own run;
the overhead ratios (env wall time per physics step) / (raw wall time per physics step),
AsyncVectorEnv with 2 workers vs 1, env creation time (make + first reset) and resident memory
per env (the env module's one-time import is timed apart, ``import_s``). Timings depend on the
machine: the JSON names it.
"""

from __future__ import annotations

import argparse
import json
import os
import platform
import resource
import time
from functools import partial
from importlib import import_module

import gymnasium as gym
import numpy as np

import contactgym
from contactgym.sim.bullet import pybullet  # the module, imported without its build-time print

#: The throughput targets (README, Throughput): overhead ratio with random actions, with the
#: baseline, creation time (s)
TARGETS = {"overhead_ratio_random": 2.0, "overhead_ratio_baseline": 3.0, "make_s": 0.5}


def targets_met(record: dict) -> bool:
    return all(record[k] <= v for k, v in TARGETS.items())


def cpu_model() -> str:
    """The processor's model name (``/proc/cpuinfo``; ``platform.processor()`` elsewhere): the
    overhead ratios move with it, so every record names it."""
    try:
        with open("/proc/cpuinfo") as f:
            for line in f:
                if line.startswith("model name"):
                    return line.split(":", 1)[1].strip()
    except OSError:
        pass
    return platform.processor() or "unknown processor"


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


def _record(env, steps: int, act) -> list:
    """The untimed recording pass of :func:`_run` (same resets, same actions): per episode, per
    physics step, the (body, joint ids, torques) of every torque command the env sent to
    PyBullet before that ``stepSimulation`` (both functions are wrapped while it steps)."""
    episodes, pending = [], []
    state = {"on": False}
    real_send, real_step = pybullet.setJointMotorControlArray, pybullet.stepSimulation

    def send(body, joints, mode, *args, **kwargs):
        if state["on"] and mode == pybullet.TORQUE_CONTROL:
            if args:  # our sim layer passes the torques by keyword
                raise RuntimeError("torques passed positionally: cannot record them")
            pending.append((body, list(joints), list(kwargs["forces"])))
        return real_send(body, joints, mode, *args, **kwargs)

    def step(*args, **kwargs):
        if state["on"]:
            episodes[-1].append(tuple(pending))
            pending.clear()
        return real_step(*args, **kwargs)

    pybullet.setJointMotorControlArray, pybullet.stepSimulation = send, step
    try:
        obs, _ = env.reset(seed=0)
        episodes.append([])
        done = 0
        while done < steps:
            state["on"] = True
            obs, _, term, trunc, _ = env.step(act(obs))
            state["on"] = False
            done += 1
            if term or trunc:
                obs, _ = env.reset()
                episodes.append([])
                if hasattr(act, "reset"):
                    act.reset()
    finally:
        pybullet.setJointMotorControlArray, pybullet.stepSimulation = real_send, real_step
    return episodes


def _raw(env, episodes: list) -> float:
    """Wall seconds of raw PyBullet stepping that replays ``episodes`` (from :func:`_record`)
    from the same reset states: per physics step, each robot's torque command and
    ``stepSimulation``, nothing else. Resets are not timed."""
    total = 0.0
    for k, physics_steps in enumerate(episodes):
        if k == 0:
            env.reset(seed=0)
        else:
            env.reset()
        cid = env.unwrapped.world.cid
        torque_mode = pybullet.TORQUE_CONTROL
        t0 = time.perf_counter()
        for sends in physics_steps:
            for body, joints, torques in sends:
                pybullet.setJointMotorControlArray(
                    body, joints, torque_mode, forces=torques, physicsClientId=cid
                )
            pybullet.stepSimulation(physicsClientId=cid)
        total += time.perf_counter() - t0
    return total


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


def measure(env_id: str, steps: int, vector: bool = True, repeat: int = 3) -> dict:
    # the env's module (and what it imports) once per process, timed apart from creation
    t0 = time.perf_counter()
    import_module(gym.spec(env_id).entry_point.split(":")[0])
    import_s = time.perf_counter() - t0
    t0 = time.perf_counter()
    env = gym.make(env_id)
    env.reset(seed=0)
    make_s = time.perf_counter() - t0
    settings = env.unwrapped.settings
    spc = settings.steps_per_control
    env.action_space.seed(0)
    # random actions drawn in advance: Box.sample costs more than a physics step
    actions = [env.action_space.sample() for _ in range(256)]

    def random_act():
        counter = iter(range(10**12))
        return lambda obs: actions[next(counter) % 256]

    recorded = _record(env, steps, random_act())
    if sum(map(len, recorded)) != steps * spc:  # every physics step sent its robots' torques
        raise RuntimeError(f"{env_id}: recorded {sum(map(len, recorded))} physics steps")
    baselines = contactgym.list_baselines(env_id)
    base_act = _BaselineAct(env, baselines[0])

    def baseline_run():
        env.reset(seed=0)
        base_act.reset()
        return _run(env, steps, base_act)

    env.reset(seed=0)
    base_act.reset()
    recorded_baseline = _record(env, steps, base_act)
    # each timing is the fastest of `repeat` rounds that alternate env and raw stepping (the
    # fastest run is the one least disturbed by the rest of the machine)
    random_wall = raw_random = baseline_wall = raw_baseline = float("inf")
    for _ in range(repeat):
        random_wall = min(random_wall, _run(env, steps, random_act()))
        raw_random = min(raw_random, _raw(env, recorded))
        baseline_wall = min(baseline_wall, baseline_run())
        raw_baseline = min(raw_baseline, _raw(env, recorded_baseline))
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
        "raw_physics_steps_per_s": physics / raw_random,
        "raw_baseline_physics_steps_per_s": physics / raw_baseline,
        "overhead_ratio_random": random_wall / raw_random,
        "overhead_ratio_baseline": baseline_wall / raw_baseline,
        "make_s": make_s,
        "import_s": import_s,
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


def _ms(dt: float) -> str:
    return f"{dt * 1e3:g} ms"


def markdown_table(records: list[dict], before: list[dict] | None = None) -> str:
    """The README's throughput table from the benchmark's JSON records (``before``: an earlier
    run's records, shown in brackets)."""
    old = {r["env"]: r for r in before or []}
    head = (
        "| env | physics step x steps per control | env steps/s, random | env steps/s, "
        "baseline | real-time factor | overhead, random | overhead, baseline in loop | "
        "AsyncVectorEnv x2 | make + reset (s) | targets met |"
    )
    lines = [head, "|" + "---|" * 10]
    for r in records:
        cells = []
        for key, fmt in (
            ("env_steps_per_s", ".0f"),
            ("baseline_env_steps_per_s", ".0f"),
            ("realtime_factor", ".2g"),
            ("overhead_ratio_random", ".2f"),
            ("overhead_ratio_baseline", ".2f"),
        ):
            cell = format(r[key], fmt)
            if r["env"] in old:
                cell += f" ({format(old[r['env']][key], fmt)})"
            cells.append(cell)
        n = int(round(r["control_dt"] / r["physics_dt"]))
        lines.append(
            f"| `{r['env'].split('/')[-1]}` | {_ms(r['physics_dt'])} x {n} | "
            + " | ".join(cells)
            + f" | {r['vector_speedup_2']:.2f} | {r['make_s']:.3f} | "
            f"{'yes' if targets_met(r) else 'no'} |"
        )
    return "\n".join(lines)


def profile(env_id: str, steps: int, baseline: bool, top: int = 25) -> None:
    """Print the functions that cost most time per env step (cProfile, by own time) in the
    random-action loop, or with the first baseline in the loop."""
    import cProfile
    import pstats

    env = gym.make(env_id)
    env.reset(seed=0)
    env.action_space.seed(0)
    if baseline:
        act = _BaselineAct(env, contactgym.list_baselines(env_id)[0])
        act.reset()
    else:
        actions = [env.action_space.sample() for _ in range(256)]
        counter = iter(range(10**12))

        def act(obs):
            return actions[next(counter) % 256]

    prof = cProfile.Profile()
    prof.runcall(_run, env, steps, act)
    env.close()
    print(f"{env_id}: {steps} env steps, {'baseline' if baseline else 'random'} actions")
    pstats.Stats(prof).sort_stats("tottime").print_stats(top)


#: the base's hooks :func:`breakdown` times, in the order ``ContactEnv.step`` calls them
STEP_HOOKS = (
    "_validate_action",
    "_apply_action",
    "_observe",
    "_pack_fields",
    "_contact_info",
    "_sane",
    "_after_step",
    "_reward_terms",
    "_task_done",
    "_is_success",
)


def _wrapper_cost(env, steps: int) -> float:
    """Seconds for ``steps`` steps of ``gymnasium.make``'s wrapper stack alone: the wrapped
    step around an env step that returns its last result at once (a stub on the instance)."""
    u = env.unwrapped
    env.reset(seed=0)
    action = env.action_space.sample()
    result = u.step(action)
    u.step = lambda action: result  # the instance's stub, removed below
    try:
        env.reset(seed=0)
        t0 = time.perf_counter()
        for _ in range(steps):
            env.step(action)
        return time.perf_counter() - t0
    finally:
        del u.step


def breakdown(env_id: str, steps: int, baseline: bool, repeat: int = 5) -> dict:
    """Where an env's step time goes, us per control step: each base hook of ``STEP_HOOKS``,
    the physics (``World.step``: the torque re-sends and ``stepSimulation``), the rest of
    ``ContactEnv.step`` (``step body``: the info dict, the checks' glue), gymnasium's wrapper
    stack (``gymnasium.make``'s wrappers around a stub step, :func:`_wrapper_cost`), the action's
    own computation (``policy``), and the raw stepping of the same physics (:func:`_raw`). Each
    entry is its fastest of ``repeat`` rounds. The hooks are timed by wrapping them, in a round
    of their own: the parts are each a little slower than in the untimed step, by in all
    ``timers`` per step."""
    env = gym.make(env_id)
    u = env.unwrapped
    env.reset(seed=0)
    env.action_space.seed(0)
    if baseline:
        act = _BaselineAct(env, contactgym.list_baselines(env_id)[0])
    else:
        actions = [env.action_space.sample() for _ in range(256)]
        counter = iter(range(10**12))
        act = lambda obs: actions[next(counter) % 256]  # noqa: E731
    if hasattr(act, "reset"):
        act.reset()
    recorded = _record(env, steps, act)
    spent: dict = {}

    def timed(name, fn):
        def call(*args, **kwargs):
            t0 = time.perf_counter()
            out = fn(*args, **kwargs)
            spent[name] = spent.get(name, 0.0) + time.perf_counter() - t0
            return out

        return call

    world_step = type(u.world).step
    best: dict = {}
    policy = timed("policy", act)
    if hasattr(act, "reset"):
        policy.reset = act.reset

    def run(target, action) -> float:
        if hasattr(act, "reset"):
            act.reset()
        return _run(target, steps, action)

    rounds = []
    for _ in range(repeat):
        wrapped = run(env, act)
        unwrapped = run(u, act)
        spent.clear()
        for name in STEP_HOOKS:
            setattr(u, name, timed(name, getattr(u, name)))
        type(u.world).step = timed("physics", world_step)
        try:
            timed_total = run(u, policy)
        finally:
            type(u.world).step = world_step
            for name in STEP_HOOKS:
                delattr(u, name)
        rounds.append(
            {
                "wrapped": wrapped,
                "unwrapped": unwrapped,
                "timed": timed_total,
                "raw": _raw(env, recorded),
                **spent,
            }
        )
    fastest = {k: min(r[k] for r in rounds) / steps * 1e6 for k in rounds[0]}
    order = ("policy", *STEP_HOOKS[:2], "physics", *STEP_HOOKS[2:])  # the order of a step
    parts = {k: fastest[k] for k in order if k in fastest}
    best = {
        "total (gymnasium.make)": fastest["wrapped"],
        "wrappers": min(_wrapper_cost(env, steps) for _ in range(repeat)) / steps * 1e6,
        **parts,
        "step body": fastest["timed"] - sum(parts.values()),
        "timers (not in total)": fastest["timed"] - fastest["unwrapped"],
        "raw physics": fastest["raw"],
    }
    env.close()
    return best


def main(argv=None) -> int:
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("--env", nargs="+", default=None, help="ids (default: the six envs' own)")
    p.add_argument("--all", action="store_true", help="every id, the *Hardware-v0 ones too")
    p.add_argument("--steps", type=int, default=2000, help="env steps per measurement")
    p.add_argument("--repeat", type=int, default=3, help="rounds per timing (the fastest counts)")
    p.add_argument("--json", default=None, help="write the records to this file")
    p.add_argument("--no-vector", action="store_true", help="skip the AsyncVectorEnv check")
    p.add_argument("--markdown", metavar="FILE", help="print the table of a JSON file and exit")
    p.add_argument("--before", metavar="FILE", help="with --markdown: earlier records to compare")
    p.add_argument("--profile", action="store_true", help="profile the step loop of --env")
    p.add_argument(
        "--breakdown", action="store_true", help="time each part of the step of --env (us/step)"
    )
    p.add_argument(
        "--baseline", action="store_true", help="with --profile/--breakdown: the baseline's loop"
    )
    args = p.parse_args(argv)
    if args.profile:
        for env_id in args.env or contactgym.env_ids(hardware=args.all):
            profile(env_id, args.steps, args.baseline)
        return 0
    if args.breakdown:
        for env_id in args.env or contactgym.env_ids(hardware=args.all):
            row = breakdown(env_id, args.steps, args.baseline)
            loop = "baseline" if args.baseline else "random actions"
            print(f"{env_id} ({loop}), us per control step, fastest of 5 rounds:")
            for k, v in row.items():
                print(f"  {k:24s} {v:8.2f}")
        return 0
    if args.markdown:
        with open(args.markdown) as f:
            records = json.load(f)
        before = None
        if args.before:
            with open(args.before) as f:
                before = json.load(f)
        print(markdown_table(records, before))
        return 0
    ids = args.env or contactgym.env_ids(hardware=args.all)
    machine = (
        f"{cpu_model()}, {platform.machine()} {os.cpu_count()} cores, "
        f"{platform.python_version()}, "
        f"peak RSS {resource.getrusage(resource.RUSAGE_SELF).ru_maxrss // 1024} MB"
    )
    records = []
    print(f"machine: {machine}")
    print(
        f"{'env':34s} {'steps/s':>9s} {'phys/s':>9s} {'RTF':>7s} {'ovh rnd':>8s} "
        f"{'ovh base':>8s} {'vec x2':>7s} {'make s':>7s} {'MB':>6s} targets"
    )
    for env_id in ids:
        r = measure(env_id, args.steps, vector=not args.no_vector, repeat=args.repeat)
        r["machine"] = machine
        r["targets_met"] = targets_met(r)
        records.append(r)
        print(
            f"{env_id:34s} {r['env_steps_per_s']:9.0f} {r['physics_steps_per_s']:9.0f} "
            f"{r['realtime_factor']:7.1f} {r['overhead_ratio_random']:8.2f} "
            f"{r['overhead_ratio_baseline']:8.2f} {r['vector_speedup_2']:7.2f} "
            f"{r['make_s']:7.3f} {r['rss_mb']:6.1f} {'met' if r['targets_met'] else 'MISSED'}"
        )
    if args.json:
        with open(args.json, "w") as f:
            json.dump(records, f, indent=1)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
