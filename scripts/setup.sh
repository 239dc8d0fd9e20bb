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
# bench_control_cost.sh): the Cortex-M4F target, QEMU to run it, valgrind to count instructions;
# and of the cross-CPU check (tests/test_cross_cpu.py): the aarch64 Linux target, its linker and C
# library, and qemu-user; and of the aarch64 wheel's check under emulation (tests/test_wheel.py):
# an aarch64 CPython with numpy, scipy, pandas and tqdm (scripts/aarch64_python.sh). Where one
# cannot be installed the test that needs it says so and skips.
if [[ ",${extras}," == *",test,"* ]]; then
  if command -v rustup > /dev/null 2>&1; then
    rustup target add thumbv7em-none-eabihf > /dev/null 2>&1 \
      || echo "setup.sh: cannot add the thumbv7em-none-eabihf target; the no_std and QEMU checks skip" >&2
    rustup target add aarch64-unknown-linux-gnu > /dev/null 2>&1 \
      || echo "setup.sh: cannot add the aarch64-unknown-linux-gnu target; the cross-CPU check skips" >&2
  else
    echo "setup.sh: no rustup; the no_std and QEMU checks skip" >&2
  fi
  missing=()
  command -v qemu-system-arm > /dev/null 2>&1 || missing+=(qemu-system-arm)
  command -v valgrind > /dev/null 2>&1 || missing+=(valgrind)
  command -v qemu-aarch64 > /dev/null 2>&1 || missing+=(qemu-user)
  command -v aarch64-linux-gnu-gcc > /dev/null 2>&1 || missing+=(gcc-aarch64-linux-gnu)
  [ -d /usr/aarch64-linux-gnu/lib ] || missing+=(libc6-dev-arm64-cross)
  if [ "${#missing[@]}" -gt 0 ]; then
    sudo=()
    [ "$(id -u)" -eq 0 ] || sudo=(sudo)
    if [ "${#sudo[@]}" -gt 0 ] && ! command -v sudo > /dev/null 2>&1; then
      echo "setup.sh: cannot install ${missing[*]} (not root, no sudo); the tests that need them skip" >&2
    elif ! { "${sudo[@]}" apt-get update -qq \
      && "${sudo[@]}" env DEBIAN_FRONTEND=noninteractive apt-get install -y -qq "${missing[@]}" > /dev/null; }; then
      echo "setup.sh: apt-get could not install ${missing[*]}; the tests that need them skip" >&2
    fi
  fi
  if command -v qemu-aarch64 > /dev/null 2>&1; then
    bash scripts/aarch64_python.sh \
      || echo "setup.sh: scripts/aarch64_python.sh failed; the aarch64 wheel's check skips" >&2
  fi
fi
