"""The evaluation's regimes (--conditions) and robustness grid (--robustness), synthetic cases."""

import argparse

import pytest

from baselines import evaluate

SURFACE = "contactgym/SurfaceTracking-v0"


def record(scenario, conditions, seed, **metrics):
    env = SURFACE.replace("-v0", "Hardware-v0") if conditions == "hardware" else SURFACE
    return {
        "env": env,
        "scenario": scenario,
        "baseline": "pid_local",
        "conditions": conditions,
        "seed": seed,
        "metrics": metrics,
        "paper": {"max_err_mm": 1.095} if scenario == "plane60" else {},
    }


@pytest.fixture(autouse=True)
def surface_hardware_id(monkeypatch):
    monkeypatch.setitem(evaluate.HARDWARE_IDS, SURFACE.replace("-v0", "Hardware-v0"), SURFACE)


def test_the_table_puts_each_hardware_row_after_its_ideal_row():
    records = [
        record("plane60", "ideal", 0, max_err_mm=0.02),
        record("circle", "ideal", 0, max_err_mm=0.01),
        record("plane60", "hardware", 0, max_err_mm=1.0),
        record("plane60", "hardware", 1, max_err_mm=1.2),
    ]
    table = evaluate.markdown_table(records)
    rows = [line for line in table.splitlines() if line.startswith("| plane60") or "circle" in line]
    assert rows[0].startswith("| plane60 | pid_local | ideal | 1 | 0.02 [paper: 1.095]")
    assert rows[1].startswith("| plane60 | pid_local | hardware | 2 | 1.1 ± 0.1 [paper: 1.095]")
    assert rows[2].startswith("| circle | pid_local | ideal | 1 |")
    assert table.count("### ") == 1  # one section per env, both regimes in it


def test_the_robustness_table_is_a_noise_by_friction_grid(tmp_path):
    """A cell is the metric, marked where an episode lost contact (!), dropped the box or blew
    up (unstable: no figure); the plot draws the failed cells as crosses."""
    records = []
    for sigma in (0.0, 1.0):
        for mu in (0.0, 0.1):
            r = record(f"plane60 force_noise={sigma:g} friction={mu:g}", "ideal", 0)
            r["robustness"] = {"scenario": "plane60", "force_noise": sigma, "friction": mu}
            r["metric"], r["metric_label"] = "max_err_mm", "max error (mm)"
            r["metrics"] = {
                "max_err_mm": 1 + 10 * sigma + mu,
                "contact_losses": int(sigma > 0 and mu == 0),
                "dropped": sigma == 0 and mu > 0,
                "unstable": False,
            }
            records.append(r)
    records[-1]["metrics"]["unstable"] = True
    table = evaluate.robustness_table(records)
    assert "pid_local on plane60, max error (mm)" in table
    assert "| force noise std (N) \\ friction | mu = 0 | mu = 0.1 |" in table
    assert "| 0 | 1 | 1.1 dropped |" in table and "| 1 | 11 ! | unstable |" in table
    (path,) = evaluate.robustness_plots(records, tmp_path)
    assert path.endswith("robustness_SurfaceTracking.png") and (tmp_path / path).stat().st_size


def test_the_plan_runs_hardware_cases_on_the_hardware_id(monkeypatch):
    hw = "contactgym/SurfaceTrackingHardware-v0"
    cases = [
        {"scenario": "plane60", "baseline": "pid_local", "seeds": [0]},
        {"scenario": "plane60", "baseline": "pid_local", "conditions": "hardware", "seeds": [0, 1]},
    ]
    monkeypatch.setattr(evaluate, "cases_for", lambda env_id, quick: cases)

    def plan(**kw):
        args = {"env": [SURFACE], "quick": True, "seeds": None, "baseline": None}
        args.update(scenario=None, conditions=None, robustness=False)
        args.update(kw)
        return [
            (e, c.get("conditions", "ideal"), s)
            for e, c, s in evaluate.plan(argparse.Namespace(**args))
        ]

    both = plan(env=[SURFACE, hw])
    assert both == [(SURFACE, "ideal", 0), (hw, "hardware", 0), (hw, "hardware", 1)]
    assert plan(env=[SURFACE, hw], conditions=["hardware"]) == both[1:]
    assert plan(env=[hw]) == both[1:]  # a hardware id selects its env's hardware cases
    assert plan(env=[SURFACE]) == both[:1]
    assert plan(env=[SURFACE], conditions=["hardware"]) == both[1:]
    assert set(plan(env=None, conditions=["ideal"])) == {
        (e, "ideal", 0) for e in evaluate.contactgym.env_ids(hardware=False)
    }


def test_bad_conditions_are_refused(capsys):
    with pytest.raises(SystemExit):
        evaluate.parse_args(["--conditions", "ideal,real"])
    assert "--conditions takes a comma-separated list" in capsys.readouterr().err
    assert evaluate.parse_args(["--conditions", "hardware"]).conditions == ["hardware"]
