"""baselines.evaluate over worker processes, and a killed evaluation resumed: the same results."""

import json
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest

from baselines import evaluate

REPO = Path(__file__).resolve().parents[1]
#: 8 short Impact-v0 episodes (quick set: 50 us control period, 0.05 s)
CASES = [
    "--env",
    "contactgym/Impact-v0",
    "--scenario",
    "randomized: fixed",
    "randomized: mass_switching",
    "fig7a: M_d=10",
    "fig7c: switching",
]
EPISODES = 8


def results(out: Path) -> list[dict]:
    records = json.loads((out / "results.json").read_text())
    for r in records:
        assert r.pop("wall_s") > 0
    return records


@pytest.fixture(scope="module")
def serial(tmp_path_factory):
    out = tmp_path_factory.mktemp("serial")
    assert evaluate.main([*CASES, "--out", str(out)]) == 0
    return out


def test_workers_give_the_serial_results_in_the_serial_order(serial, tmp_path):
    assert evaluate.main([*CASES, "--out", str(tmp_path), "--workers", "2"]) == 0
    assert len(results(serial)) == EPISODES
    assert results(tmp_path) == results(serial)
    assert (tmp_path / "results.md").read_text() == (serial / "results.md").read_text()
    lines = (tmp_path / "episodes.jsonl").read_text().splitlines()
    assert len(lines) == EPISODES and len(list((tmp_path / "episodes").glob("*.npz"))) == EPISODES


def test_killed_evaluation_resumes_to_the_uninterrupted_results(serial, tmp_path):
    cmd = [sys.executable, "-m", "baselines.evaluate", *CASES, "--out", str(tmp_path)]
    env = {**os.environ, "PYTHONPATH": str(REPO)}
    lines = tmp_path / "episodes.jsonl"
    proc = subprocess.Popen(
        cmd, cwd=REPO, env=env, stdout=subprocess.DEVNULL, stderr=subprocess.PIPE
    )
    try:
        deadline = time.monotonic() + 120
        while not (lines.exists() and lines.read_text().count("\n") >= 2):
            assert proc.poll() is None, proc.stderr.read().decode()[-2000:]
            assert time.monotonic() < deadline
            time.sleep(0.02)
        proc.send_signal(signal.SIGKILL)
    finally:
        proc.kill()
        proc.wait()
        proc.stderr.close()
    done = lines.read_text().count("\n")
    assert 2 <= done < EPISODES and not (tmp_path / "results.json").exists()

    resumed = subprocess.run(
        [*cmd, "--resume"], cwd=REPO, env=env, capture_output=True, text=True, timeout=300
    )
    assert resumed.returncode == 0, resumed.stderr[-2000:]
    assert f"resuming: {done} of {EPISODES} episodes already done" in resumed.stderr
    assert results(tmp_path) == results(serial)
    assert (tmp_path / "results.md").read_text() == (serial / "results.md").read_text()
    assert lines.read_text().count("\n") == EPISODES  # the finished episodes did not run again


def test_resume_of_a_finished_run_runs_nothing(serial, tmp_path, capsys, monkeypatch):
    out = tmp_path / "copy"
    out.mkdir()
    for name in ("episodes.jsonl", "results.json"):
        (out / name).write_text((serial / name).read_text())

    def no_episode(*args):
        raise AssertionError("an episode ran again")

    monkeypatch.setattr(evaluate, "run_episode", no_episode)
    assert evaluate.main([*CASES, "--out", str(out), "--resume", "--no-plots"]) == 0
    assert f"resuming: {EPISODES} of {EPISODES}" in capsys.readouterr().err
    assert results(out) == results(serial)


def test_a_changed_case_is_not_taken_from_an_earlier_run():
    (case,) = [
        c for c in evaluate.cases_for("contactgym/Impact-v0", True) if "fig7a" in c["scenario"]
    ]
    changed = {**case, "env_kwargs": {**case["env_kwargs"], "duration": 0.01}}
    key = evaluate.job_key("contactgym/Impact-v0", case, 0)
    assert key == evaluate.job_key("contactgym/Impact-v0", dict(case), 0)
    assert key != evaluate.job_key("contactgym/Impact-v0", changed, 0)
    assert key != evaluate.job_key("contactgym/Impact-v0", case, 1)


@pytest.mark.parametrize(
    "args, message",
    [
        (["--workers", "0"], "--workers must be >= 1"),
        (["--address", "127.0.0.1:6379"], "--address needs --ray"),
        (["--ray", "--workers", "2"], "not allowed with argument"),
    ],
)
def test_bad_parallel_arguments_are_refused(args, message, capsys):
    with pytest.raises(SystemExit):
        evaluate.parse_args(args)
    assert message in capsys.readouterr().err
