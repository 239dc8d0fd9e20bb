#!/usr/bin/env bash
# All tests on a fresh machine: Rust (fmt, clippy, cargo test) and Python (ruff, pytest).
set -euo pipefail
cd "$(dirname "$0")/.."
bash scripts/setup.sh test
cargo fmt --all -- --check
cargo clippy --workspace --all-targets -- -D warnings
cargo test
# The controller crate builds with no std: the bare-metal target has none, so any use of std fails.
if rustup target list --installed 2> /dev/null | grep -qx thumbv7em-none-eabihf; then
  cargo build --quiet -p niasa-control -p niasa-control-ffi --no-default-features \
    --target thumbv7em-none-eabihf
else
  echo "test.sh: the thumbv7em-none-eabihf target is not installed: the no_std build check skips" >&2
fi
cargo fmt --manifest-path tests/qemu/Cargo.toml -- --check
# Broken intra-doc links are errors (units are written \[N\], not read as links).
RUSTDOCFLAGS="-D warnings" cargo doc --workspace --no-deps
.venv/bin/ruff check python tests benches examples
.venv/bin/ruff format --check python tests benches examples
# The whole package type-checks clean (configured in pyproject's [tool.mypy]).
.venv/bin/python -m mypy python/niasa
# The hand-written stub of the extension matches the compiled module (names and signatures).
.venv/bin/python -m mypy.stubtest niasa._core
# pytest exits 5 when it collects nothing: set -e turns that into a failure too. It also runs
# the examples, every code block of README.md and docs/, and `mkdocs build --strict`
# (tests/test_examples.py, tests/test_docs.py).
.venv/bin/python -m pytest
