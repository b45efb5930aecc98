#!/usr/bin/env bash
# Set up the environment, then run the baseline evaluation (the main job), headless.
# Extra arguments go to `python -m baselines.evaluate` (e.g. --full, --env ID, --out DIR).
set -euo pipefail
cd "$(dirname "$0")/.."
VENV=$(bash scripts/setup.sh | tail -n 1)
"$VENV/bin/python" -m baselines.evaluate "$@"
