"""The release build of niasa-control-ffi that the C-ABI tests link or load
(tests/test_embedded.py, tests/test_external.py)."""

from __future__ import annotations

import json
import subprocess
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]


def target_dir() -> Path:
    """cargo's target directory for this workspace."""
    meta = subprocess.run(
        ["cargo", "metadata", "--format-version", "1", "--no-deps"],
        cwd=ROOT,
        check=True,
        capture_output=True,
        text=True,
    )
    return Path(json.loads(meta.stdout)["target_directory"])


def ffi_artifact(name: str) -> Path:
    """``name`` (e.g. ``libniasa_control_ffi.a`` or ``.so``) in cargo's release directory, after
    ``cargo build --release -p niasa-control-ffi`` (a no-op when it is fresh)."""
    subprocess.run(
        ["cargo", "build", "--release", "--quiet", "-p", "niasa-control-ffi"], cwd=ROOT, check=True
    )
    path = target_dir() / "release" / name
    assert path.is_file(), f"cargo built no {path}"
    return path
