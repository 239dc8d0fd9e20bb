#!/usr/bin/env bash
# All tests on a fresh machine: Rust (fmt, clippy, cargo test) and Python (ruff, pytest).
set -euo pipefail
cd "$(dirname "$0")/.."
bash scripts/setup.sh test
cargo fmt --all -- --check
cargo clippy --workspace --all-targets -- -D warnings
cargo test
# Broken intra-doc links are errors (units are written \[N\], not read as links).
RUSTDOCFLAGS="-D warnings" cargo doc --workspace --no-deps
.venv/bin/ruff check python tests benches examples
.venv/bin/ruff format --check python tests benches examples
# The hand-written stub of the extension matches the compiled module (names and signatures).
.venv/bin/python -m mypy.stubtest niasa._core
# pytest exits 5 when it collects nothing: set -e turns that into a failure too. It also runs
# the examples, every code block of README.md and docs/, and `mkdocs build --strict`
# (tests/test_examples.py, tests/test_docs.py).
.venv/bin/python -m pytest
