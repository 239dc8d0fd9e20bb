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

# The test set-up of the embedded controller crate (tests/test_embedded.py, benches/
# bench_control_cost.sh): the Cortex-M4F target, QEMU to run it, valgrind to count instructions.
# Where one cannot be installed the test that needs it says so and skips.
if [[ ",${extras}," == *",test,"* ]]; then
  if command -v rustup > /dev/null 2>&1; then
    rustup target add thumbv7em-none-eabihf > /dev/null 2>&1 \
      || echo "setup.sh: cannot add the thumbv7em-none-eabihf target; the no_std and QEMU checks skip" >&2
  else
    echo "setup.sh: no rustup; the no_std and QEMU checks skip" >&2
  fi
  missing=()
  command -v qemu-system-arm > /dev/null 2>&1 || missing+=(qemu-system-arm)
  command -v valgrind > /dev/null 2>&1 || missing+=(valgrind)
  if [ "${#missing[@]}" -gt 0 ]; then
    if [ "$(id -u)" -eq 0 ]; then
      apt-get update -qq && DEBIAN_FRONTEND=noninteractive apt-get install -y -qq "${missing[@]}" > /dev/null
    elif command -v sudo > /dev/null 2>&1; then
      sudo apt-get update -qq && sudo DEBIAN_FRONTEND=noninteractive apt-get install -y -qq "${missing[@]}" > /dev/null
    else
      echo "setup.sh: cannot install ${missing[*]} (not root, no sudo); the QEMU test skips" >&2
    fi
  fi
fi
