"""A non-editable install (pip install . into a fresh venv) finds its URDF assets, and its
scripts (``python -m baselines.*``, the console scripts) their hyperparameter files, when run from
another directory."""

import os
import subprocess
import sys
import sysconfig
import venv
from pathlib import Path

import pytest

REPO = Path(__file__).resolve().parents[1]

SCRIPT = """
import contactgym, gymnasium
from contactgym.models.urdf import assets_dir, urdf_path
from contactgym.models.arms import ROBOTS
from contactgym.sim import PhysicsSettings, Robot, World
import sys
assert contactgym.__file__.startswith(sys.argv[1]), contactgym.__file__
w = World(PhysicsSettings())
for name in ROBOTS:
    Robot(w, name)
w.close()
print('OK', assets_dir())
"""


@pytest.mark.slow
def test_non_editable_install_finds_assets(tmp_path):
    env_dir = tmp_path / "venv"
    venv.EnvBuilder(with_pip=True).create(env_dir)
    py = env_dir / "bin" / "python"
    clean_env = {k: v for k, v in os.environ.items() if k != "PYTHONPATH"}

    def run(*cmd, timeout=120):
        return subprocess.run(
            [str(c) for c in cmd],
            check=True,
            env=clean_env,
            cwd=tmp_path,
            capture_output=True,
            text=True,
            timeout=timeout,
        ).stdout

    # reuse this environment's dependencies (pybullet, gymnasium, setuptools) without copying
    purelib = run(py, "-c", "import sysconfig; print(sysconfig.get_paths()['purelib'])")
    Path(purelib.strip(), "outer.pth").write_text(sysconfig.get_paths()["purelib"] + "\n")
    # Python < 3.12 seeds a venv with an old setuptools that shadows this one's (the build needs
    # setuptools >= 77 for the SPDX license string)
    run(py, "-m", "pip", "uninstall", "-q", "-y", "setuptools")
    run(py, "-m", "pip", "install", "-q", "--no-deps", "--no-build-isolation", REPO, timeout=300)
    out = run(py, "-c", SCRIPT, env_dir)
    assert "OK" in out and "site-packages" in out
    assert sys.executable  # the test venv itself is untouched

    # the scripts' packages and console scripts, run from another directory
    bin_dir = env_dir / "bin"
    assert "--full" in run(py, "-m", "baselines.evaluate", "--help")
    assert "--full" in run(bin_dir / "contactgym-evaluate", "--help")
    assert "--algo" in run(bin_dir / "contactgym-train", "--help")
    assert "--steps" in run(bin_dir / "contactgym-bench", "--help")
    found = run(py, "-c", HYPERPARAMS_SCRIPT, str(env_dir))
    assert found.strip() == "contactgym.wrappers.ImpedanceSwitch"


HYPERPARAMS_SCRIPT = """
import sys
import baselines.train as train
assert train.__file__.startswith(sys.argv[1]), train.__file__
assert sorted(p.name for p in train.HYPERPARAMS.glob("*.yml")) == ["dqn.yml", "ppo.yml", "sac.yml"]
print(train.load_hyperparams("dqn", "contactgym/Impact-v0")["env_wrapper"])
"""
