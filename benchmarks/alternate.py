"""The throughput benchmark on two versions of the code, alternating, to compare them fairly.

    python -m benchmarks.alternate --old REV [--runs 5] [--out DIR] [-- THROUGHPUT ARGS]

Checks out ``REV`` (a commit of this repository) into a temporary git worktree, then runs
``python -m benchmarks.throughput`` (default arguments: the README's ``--steps 4000 --repeat
7``) ``--runs`` times on each version, old and new in turn, in fresh processes that import
each version's ``contactgym``. Every run's JSON goes to ``DIR/old_<i>.json`` and
``DIR/new_<i>.json``; the summary (``DIR/summary.md``, also printed) lists every run's overhead
ratios per env, not the best, and in how many runs each version met the targets. Run it on an
idle machine: the ratios move with anything else that runs.
"""

from __future__ import annotations

import argparse
import json
import os
import subprocess
import sys
import tempfile
from pathlib import Path

from .throughput import TARGETS

ROOT = Path(__file__).resolve().parents[1]


def _run(tree: Path, out: Path, extra: list[str]) -> list[dict]:
    env = dict(os.environ, PYTHONPATH=str(tree))
    cmd = [sys.executable, "-m", "benchmarks.throughput", *extra, "--json", str(out)]
    subprocess.run(cmd, cwd=tree, env=env, check=True, stdout=subprocess.DEVNULL)
    return json.loads(out.read_text())


def summary(runs: dict[str, list[list[dict]]]) -> str:
    """The markdown table of every run: per env, each version's ratios run by run."""
    envs = sorted({r["env"] for records in runs.values() for run in records for r in run})
    lines = [
        "| env | version | random ratio per run | baseline ratio per run | runs meeting both |",
        "|---|---|---|---|---|",
    ]
    met_all = {}
    for env in envs:
        for version, records in runs.items():
            rows = [next(r for r in run if r["env"] == env) for run in records]
            rnd = ", ".join(f"{r['overhead_ratio_random']:.2f}" for r in rows)
            base = ", ".join(f"{r['overhead_ratio_baseline']:.2f}" for r in rows)
            ok = sum(
                r["overhead_ratio_random"] <= TARGETS["overhead_ratio_random"]
                and r["overhead_ratio_baseline"] <= TARGETS["overhead_ratio_baseline"]
                for r in rows
            )
            lines.append(
                f"| {env.split('/')[-1]} | {version} | {rnd} | {base} | {ok}/{len(rows)} |"
            )
    for version, records in runs.items():
        met_all[version] = sum(
            all(
                r["overhead_ratio_random"] <= TARGETS["overhead_ratio_random"]
                and r["overhead_ratio_baseline"] <= TARGETS["overhead_ratio_baseline"]
                for r in run
            )
            for run in records
        )
        lines.append("")
        lines.append(
            f"{version}: the targets (random <= {TARGETS['overhead_ratio_random']}, baseline <= "
            f"{TARGETS['overhead_ratio_baseline']}) held for every env in {met_all[version]} of "
            f"{len(records)} runs"
        )
    return "\n".join(lines)


def main(argv=None) -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--old", required=True, help="the commit to compare against")
    parser.add_argument("--runs", type=int, default=5)
    parser.add_argument("--out", type=Path, default=Path("results/alternate"))
    parser.add_argument("extra", nargs="*", help="arguments for benchmarks.throughput")
    args = parser.parse_args(argv)
    extra = args.extra or ["--steps", "4000", "--repeat", "7"]
    # absolute: each run's process works in its own tree, where a relative path would not exist
    args.out = args.out.resolve()
    args.out.mkdir(parents=True, exist_ok=True)
    with tempfile.TemporaryDirectory() as tmp:
        old_tree = Path(tmp) / "old"
        subprocess.run(
            ["git", "worktree", "add", "--detach", str(old_tree), args.old],
            cwd=ROOT,
            check=True,
            capture_output=True,
        )
        try:
            runs: dict[str, list] = {"old": [], "new": []}
            for i in range(1, args.runs + 1):
                for version, tree in (("old", old_tree), ("new", ROOT)):
                    print(f"[alternate] run {i}/{args.runs}: {version}", flush=True)
                    runs[version].append(_run(tree, args.out / f"{version}_{i}.json", extra))
        finally:
            subprocess.run(
                ["git", "worktree", "remove", "--force", str(old_tree)],
                cwd=ROOT,
                check=False,
                capture_output=True,
            )
    text = summary(runs)
    (args.out / "summary.md").write_text(text + "\n")
    print(text)


if __name__ == "__main__":
    main()
