#!/usr/bin/env bash
# The main job on a fresh machine: install (with the plotting extra), then reproduce the paper's
# evaluation on the default stage with reduced counts; the report goes to ./niasa-report.
# Extra arguments are passed on, e.g. `bash scripts/run.sh --out DIR` or, for the paper's full
# counts, `.venv/bin/niasa reproduce` after this has run once.
set -euo pipefail
cd "$(dirname "$0")/.."
bash scripts/setup.sh plot
.venv/bin/niasa reproduce --quick "$@"
