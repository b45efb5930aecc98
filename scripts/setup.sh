#!/usr/bin/env bash
# Create (or reuse) the project's virtual environment and install contactgym with its extras.
# torch is pinned to the CPU build by .ci/constraints.txt (an unpinned torch pulls CUDA wheels).
# The install is skipped when the venv already holds it for this checkout, pyproject.toml, the
# constraints and this script (a stamp in the venv); the last line printed is the venv's path.
set -euo pipefail
cd "$(dirname "$0")/.."
VENV="${CONTACTGYM_VENV:-.venv}"
if [ ! -x "$VENV/bin/python" ]; then
  python3 -m venv "$VENV"
fi
STAMP="$VENV/.contactgym-install"
# the editable install points at this checkout: its path is part of what the stamp records
WANT=$("$VENV/bin/python" - "$PWD" pyproject.toml .ci/constraints.txt scripts/setup.sh <<'EOF'
import hashlib, sys
h = hashlib.sha256(sys.argv[1].encode())
for name in sys.argv[2:]:
    with open(name, "rb") as f:
        h.update(f.read())
print(h.hexdigest())
EOF
)
if [ "$(cat "$STAMP" 2>/dev/null)" != "$WANT" ]; then
  "$VENV/bin/python" -m pip install -q --disable-pip-version-check --upgrade pip
  # setuptools' note on every editable install (its import hook) is information, not a problem
  PYTHONWARNINGS="ignore:Editable installation" "$VENV/bin/python" -m pip install -q \
    --disable-pip-version-check -c .ci/constraints.txt -e ".[test,rl,distributed]"
  echo "$WANT" > "$STAMP"
fi
echo "$VENV"
