#!/usr/bin/env bash
# Creates .venv (if missing) and installs niasa into it, built from source by maturin (release).
# Usage: scripts/setup.sh [extras]   e.g. scripts/setup.sh test
set -euo pipefail
cd "$(dirname "$0")/.."
extras="${1:-}"
if [ ! -x .venv/bin/python ]; then
  python3 -m venv .venv
fi
.venv/bin/python -m pip install --quiet --upgrade pip
if [ -n "$extras" ]; then
  .venv/bin/python -m pip install --quiet ".[${extras}]"
else
  .venv/bin/python -m pip install --quiet .
fi
