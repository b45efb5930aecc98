#!/usr/bin/env bash
# Create (or reuse) the project's virtual environment and install contactgym with its extras.
# torch is pinned to the CPU build by .ci/constraints.txt (an unpinned torch pulls CUDA wheels).
set -euo pipefail
cd "$(dirname "$0")/.."
VENV="${CONTACTGYM_VENV:-.venv}"
if [ ! -x "$VENV/bin/python" ]; then
  python3 -m venv "$VENV"
fi
"$VENV/bin/python" -m pip install -q --disable-pip-version-check --upgrade pip
"$VENV/bin/python" -m pip install -q --disable-pip-version-check -c .ci/constraints.txt \
  -e ".[test,rl]"
echo "$VENV"
