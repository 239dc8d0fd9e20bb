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

# The test set-up renders the reproduction report in headless Chromium (Debian's package).
if [[ ",${extras}," == *",test,"* ]] && ! command -v chromium > /dev/null 2>&1; then
  if [ "$(id -u)" -eq 0 ]; then
    apt-get update -qq && DEBIAN_FRONTEND=noninteractive apt-get install -y -qq chromium > /dev/null
  elif command -v sudo > /dev/null 2>&1; then
    sudo apt-get update -qq && sudo DEBIAN_FRONTEND=noninteractive apt-get install -y -qq chromium > /dev/null
  else
    echo "setup.sh: cannot install chromium (not root, no sudo); the browser test will fail" >&2
  fi
fi
