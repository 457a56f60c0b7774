#!/usr/bin/env bash
# Create or update .venv: torch==2.13.0 first (the CPU wheel on disk), then the project with all extras.
# Skips the pip step when pyproject.toml has not changed since the last successful set-up.
set -euo pipefail
cd "$(dirname "$0")/.."
PY="${PYTHON:-python3}"
[ -x .venv/bin/python ] || "$PY" -m venv .venv
stamp=.venv/.tracking-zoo-setup
want="$(sha256sum pyproject.toml | cut -d' ' -f1)"
if [ -f "$stamp" ] && [ "$(cat "$stamp")" = "$want" ] && .venv/bin/python -c "import tracking_zoo" 2>/dev/null; then
  exit 0
fi
.venv/bin/pip install -q --upgrade pip setuptools wheel 2>&1 | grep -v "is ignored" || true
.venv/bin/pip install -q torch==2.13.0 2>&1 | grep -v "is ignored" || true
.venv/bin/pip install -q -e ".[all]" 2>&1 | grep -v "is ignored" || true
.venv/bin/python -c "import tracking_zoo, torch, open3d" || { echo "set-up failed: see the pip output above" >&2; exit 1; }
echo "$want" > "$stamp"
