#!/usr/bin/env bash
# All tests on a fresh machine: Rust (fmt, clippy, cargo test) and Python (ruff, pytest).
set -euo pipefail
cd "$(dirname "$0")/.."
bash scripts/setup.sh test
cargo fmt --all -- --check
cargo clippy --workspace --all-targets -- -D warnings
cargo test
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
