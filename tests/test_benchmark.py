"""The throughput benchmark's measurements run and are consistent (its timings are not asserted:
they belong to the benchmark's own runs, see the README's Throughput)."""

import math

from benchmarks import throughput as T

ENV = "contactgym/CartesianRegulation-v0"


def test_measure_reports_every_ratio():
    r = T.measure(ENV, 200, vector=False, repeat=1)
    for key in ("overhead_ratio_random", "overhead_ratio_baseline", "make_s", "rss_mb"):
        assert math.isfinite(r[key]) and r[key] > 0, key
    # env time includes the physics the raw replay times alone
    assert r["overhead_ratio_random"] > 1.0 and r["overhead_ratio_baseline"] > 1.0


def test_breakdown_times_every_part_of_the_step():
    for baseline in (False, True):
        row = T.breakdown(ENV, 200, baseline, repeat=1)
        parts = ("policy", *T.STEP_HOOKS, "physics", "step body", "raw physics", "wrappers")
        for key in parts:
            assert math.isfinite(row[key]) and row[key] > 0, (baseline, key)
        # the baseline's own computation is part of its loop; a random action's costs ~nothing
        assert (row["policy"] > 2.0) == baseline
        # the env advances the same physics the raw replay does, with the env's work around it
        assert row["physics"] > 0.8 * row["raw physics"]
