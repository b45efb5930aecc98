"""Ray: a sweep killed and resumed, a sweep and an evaluation on a running (loopback) cluster,
RLlib env ids. Selected with ``-m ray``; skipped without the ``distributed`` extra."""

import json
import os
import shutil
import signal
import socket
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import pytest

pytest.importorskip("ray")
pytest.importorskip("stable_baselines3")
import psutil  # noqa: E402  (Ray ships it)

from baselines import evaluate, sweep  # noqa: E402
from contactgym.integrations import register_rllib  # noqa: E402

pytestmark = pytest.mark.ray

REPO = Path(__file__).resolve().parents[1]
RAY = str(Path(sys.executable).with_name("ray"))
#: 2 training trials of 300 steps on 5 ms Impact-v0 episodes, evaluated every 100 steps
TINY = """
metric: peak_force_N
mode: min
max_concurrent: {concurrent}
trial:
  kind: train
  env: contactgym/Impact-v0
  algo: dqn
  wrapper: impedance
  wrapper_kwargs: {{decision_period: 10}}
  env_kwargs: {{duration: 0.005}}
  reset_options: {{randomize: true}}
  seed: {{grid: [0, 1]}}
  timesteps: 300
  eval_freq: 100
  eval_episodes: 1
  compare: [mass_switching]
  hyperparams: {{learning_starts: 50, buffer_size: 500, policy_kwargs: "dict(net_arch=[8])"}}
"""


def stop_processes_under(*marks: str) -> None:
    """End the Ray processes a test started: those whose command line names one of ``marks``
    (its Ray temp folder, its head's address) and their children, by process id (``ray stop``
    would end every Ray process on the machine)."""
    procs = {}
    for p in psutil.process_iter(["cmdline", "status"]):
        try:
            if p.pid == os.getpid() or p.info["status"] == psutil.STATUS_ZOMBIE:
                continue
            if any(m in a for m in marks for a in p.info["cmdline"] or []):
                procs.update({c.pid: c for c in [p, *p.children(recursive=True)]})
        except psutil.Error:
            continue
    for p in procs.values():
        try:
            p.terminate()
        except psutil.Error:
            pass
    deadline = time.monotonic() + 5
    while time.monotonic() < deadline and any(map(running, procs.values())):
        time.sleep(0.1)
    for p in filter(running, procs.values()):
        p.kill()


def running(p) -> bool:
    """Not ended (a zombie without a reaping parent has ended)."""
    try:
        return p.status() != psutil.STATUS_ZOMBIE
    except psutil.Error:
        return False


@pytest.fixture(scope="module")
def ray_env():
    """Environment for Ray processes: this tree importable, a Ray temp folder of their own."""
    tmp = tempfile.mkdtemp(prefix="cgray", dir="/tmp")  # short: Ray's socket paths are limited
    env = {**os.environ, "PYTHONPATH": str(REPO), "RAY_TMPDIR": tmp}
    env["RAY_USAGE_STATS_ENABLED"] = "0"
    try:
        yield env
    finally:
        stop_processes_under(tmp)
        shutil.rmtree(tmp, ignore_errors=True)


def run_sweep(env, *args, timeout=240):
    return subprocess.run(
        [sys.executable, "-m", "baselines.sweep", *map(str, args)],
        cwd=REPO,
        env=env,
        capture_output=True,
        text=True,
        timeout=timeout,
    )


def rows(out: Path) -> list[dict]:
    import csv

    with (out / "sweep.csv").open() as f:
        return list(csv.DictReader(f))


@pytest.fixture(scope="module")
def resumed_sweep(ray_env, tmp_path_factory):
    """The tiny sweep on local Ray, its driver killed once the first trial finished, resumed."""
    tmp = tmp_path_factory.mktemp("sweep")
    config, out = tmp / "tiny.yml", tmp / "out"
    env = {**ray_env, "RAY_TMPDIR": os.path.join(ray_env["RAY_TMPDIR"], "local")}
    config.write_text(TINY.format(concurrent=1))
    first = out / "trials" / "trial_00000"
    proc = subprocess.Popen(
        [sys.executable, "-m", "baselines.sweep", str(config), "--out", str(out)],
        cwd=REPO,
        env=env,
        stdout=subprocess.PIPE,
        stderr=subprocess.STDOUT,
    )
    try:
        deadline = time.monotonic() + 180
        while not (first / "trial_result.json").exists():
            assert proc.poll() is None, proc.stdout.read().decode()[-3000:]
            assert time.monotonic() < deadline
            time.sleep(0.1)
        proc.send_signal(signal.SIGKILL)
        proc.wait()
    finally:
        proc.kill()
        proc.wait()
        proc.stdout.close()
        stop_processes_under(env["RAY_TMPDIR"])  # the local instance's orphans
    assert not (out / "trials" / "trial_00001" / "trial_result.json").exists()
    stamps = {p: p.stat().st_mtime_ns for p in (first / "trial_result.json", first / "train")}
    resumed = run_sweep(env, config, "--out", out, "--resume")
    return out, stamps, resumed


def test_killed_sweep_resumes_without_rerunning_the_finished_trial(resumed_sweep):
    out, stamps, resumed = resumed_sweep
    assert resumed.returncode == 0, resumed.stdout + resumed.stderr[-3000:]
    assert "1 of 2 trials finished before" in resumed.stdout
    assert {p: p.stat().st_mtime_ns for p in stamps} == stamps  # trial 0 did not run again
    table = rows(out)
    assert [(r["trial"], r["status"], r["seed"]) for r in table] == [
        ("00000", "done", "0"),
        ("00001", "done", "1"),
    ]
    assert all(float(r["peak_force_N"]) > 0 and float(r["wall_s"]) > 0 for r in table)
    assert "analytic.mass_switching.peak_force_N" in table[0]
    md = (out / "sweep.md").read_text()
    assert "| 00000 | done | 0 |" in md and "| 00001 | done | 1 |" in md
    assert (out / "sweep.png").stat().st_size > 0
    assert "best: trial" in resumed.stdout
    # periodic evaluations reached Tune while trial 1 trained, then its final result
    lines = (out / "trials" / "trial_00001" / "result.json").read_text().splitlines()
    assert [json.loads(x).get("timesteps") for x in lines] == [100, 200, 300]
    # a line per trial and event, no walls of Ray logs
    assert "Traceback" not in resumed.stdout + resumed.stderr
    assert len((resumed.stdout + resumed.stderr).splitlines()) < 20


@pytest.fixture(scope="module")
def ray_head(ray_env):
    """A Ray head on the loopback interface; stopped, with all its processes, afterwards."""
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        port = s.getsockname()[1]
    head_env = {**ray_env, "RAY_ENABLE_WINDOWS_OR_OSX_CLUSTER": "0"}  # bind to loopback only
    temp = Path(ray_env["RAY_TMPDIR"], "head")
    cmd = [RAY, "start", "--head", "--port", str(port), "--node-ip-address", "127.0.0.1"]
    cmd += ["--include-dashboard=false", "--temp-dir", str(temp), "--num-cpus", "2"]
    try:
        subprocess.run(cmd, env=head_env, check=True, capture_output=True, timeout=120)
        yield f"127.0.0.1:{port}"
    finally:
        stop_processes_under(str(temp), f"127.0.0.1:{port}")


def test_sweep_runs_unchanged_on_a_running_cluster(resumed_sweep, ray_head, ray_env, tmp_path):
    config = tmp_path / "tiny.yml"
    config.write_text(TINY.format(concurrent=2))
    result = run_sweep(ray_env, config, "--out", tmp_path / "out", "--address", ray_head)
    assert result.returncode == 0, result.stdout + result.stderr[-3000:]
    assert f"on the Ray cluster at {ray_head}" in result.stdout
    # the same trials as on local Ray, interrupted or not: the same numbers
    local = {r["trial"]: r["peak_force_N"] for r in rows(resumed_sweep[0])}
    assert {r["trial"]: r["peak_force_N"] for r in rows(tmp_path / "out")} == local


def test_evaluation_as_ray_tasks_on_a_cluster_matches_the_serial_run(ray_head, ray_env, tmp_path):
    cases = ["--env", "contactgym/Impact-v0", "--scenario", "randomized: fixed", "--no-plots"]
    assert evaluate.main([*cases, "--out", str(tmp_path / "serial")]) == 0
    result = subprocess.run(
        [sys.executable, "-m", "baselines.evaluate", *cases, "--out", str(tmp_path / "ray")]
        + ["--ray", "--address", ray_head],
        cwd=REPO,
        env=ray_env,
        capture_output=True,
        text=True,
        timeout=180,
    )
    assert result.returncode == 0, result.stderr[-3000:]

    def records(name):
        rs = json.loads((tmp_path / name / "results.json").read_text())
        return [{k: v for k, v in r.items() if k != "wall_s"} for r in rs]

    assert len(records("ray")) == 3 and records("ray") == records("serial")


def test_register_rllib_registers_every_id_with_flat_observations():
    from ray.tune.registry import ENV_CREATOR, _global_registry

    import contactgym

    assert register_rllib() == contactgym.env_ids()
    creator = _global_registry.get(ENV_CREATOR, "contactgym/Impact-v0")
    env = creator({"duration": 0.001})
    try:
        obs, _ = env.reset(seed=0)
        assert env.observation_space.shape == obs.shape and obs.ndim == 1
    finally:
        env.close()
    register_rllib(["contactgym/Impact-v0"], flatten=False)
    dict_env = _global_registry.get(ENV_CREATOR, "contactgym/Impact-v0")({})
    assert isinstance(dict_env.reset(seed=0)[0], dict)
    dict_env.close()
    with pytest.raises(ValueError, match="unknown env id 'contactgym/Nope-v0'"):
        register_rllib(["contactgym/Nope-v0"])


def test_schedulers_stop_on_the_training_timesteps():
    from ray.tune.schedulers import ASHAScheduler, MedianStoppingRule

    config = {"trial": {"kind": "train", "timesteps": 8000}}
    asha = sweep.make_scheduler({**config, "scheduler": {"type": "asha", "grace_period": 1000}})
    assert isinstance(asha, ASHAScheduler)
    assert asha._time_attr == "timesteps" and asha._max_t == 8000
    median = sweep.make_scheduler({**config, "scheduler": {"type": "median"}})
    assert isinstance(median, MedianStoppingRule) and median._time_attr == "timesteps"
    with pytest.raises(sweep.SweepConfigError, match="scheduler"):
        sweep.make_scheduler({**config, "scheduler": {"type": "asha", "patience": 3}})
    assert sweep.make_scheduler(config) is None
