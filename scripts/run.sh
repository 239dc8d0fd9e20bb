#!/usr/bin/env bash
# The main job on a fresh machine: install, then run the `niasa` command on the default stage.
set -euo pipefail
cd "$(dirname "$0")/.."
bash scripts/setup.sh
.venv/bin/niasa "$@"
