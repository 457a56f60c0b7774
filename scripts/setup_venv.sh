#!/usr/bin/env bash
# Create or update .venv: torch==2.13.0 first (the CPU wheel on disk), then the project with all extras.
# Skips the pip step when pyproject.toml and this script have not changed since the last successful set-up.
set -euo pipefail
cd "$(dirname "$0")/.."
PY="${PYTHON:-python3}"
[ -x .venv/bin/python ] || "$PY" -m venv .venv
stamp=.venv/.tracking-zoo-setup
want="$(cat pyproject.toml scripts/setup_venv.sh | sha256sum | cut -d' ' -f1)"
if [ -f "$stamp" ] && [ "$(cat "$stamp")" = "$want" ] && .venv/bin/python -c "import tracking_zoo" 2>/dev/null; then
  exit 0
fi
.venv/bin/pip install -q --upgrade pip setuptools wheel 2>&1 | grep -v "is ignored" || true
.venv/bin/pip install -q torch==2.13.0 2>&1 | grep -v "is ignored" || true
.venv/bin/pip install -q -e ".[all]" 2>&1 | grep -v "is ignored" || true
# Pins exact old versions of everything; the parts we use need only torch and numpy (pyproject.toml).
.venv/bin/pip install -q --no-deps cgn-pytorch==0.4.3 2>&1 | grep -v "is ignored\|requires\|dependency conflicts\|dependency resolver" || true
.venv/bin/python -c "import tracking_zoo, torch, open3d, importlib.util as u; assert u.find_spec('cgn_pytorch')" || { echo "set-up failed: see the pip output above" >&2; exit 1; }
echo "$want" > "$stamp"
