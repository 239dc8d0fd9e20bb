"""Campaign checkpoints: finished chains appended to a JSON-lines file as they complete.

The first line identifies the campaign (a SHA-256 fingerprint of every setting); each further
line holds one chain's results with its own checksum. Floats are written with ``repr`` and so
read back bit for bit. A last line without its newline is a write cut short by an interruption
(the chain was in flight) and is dropped; anything else that does not parse, or a fingerprint
that differs, is refused with :class:`~niasa.errors.CheckpointError`.
"""

from __future__ import annotations

import hashlib
import json
import os
from pathlib import Path
from typing import Any

import numpy as np

from niasa.errors import CheckpointError

__all__ = ["Checkpoint"]

_FORMAT = "niasa-campaign-checkpoint/1"


def _digest(key: list[Any], data: dict[str, Any]) -> str:
    text = json.dumps([key, data], sort_keys=True, allow_nan=True)
    return hashlib.sha256(text.encode()).hexdigest()


class Checkpoint:
    """A checkpoint file at ``path`` for the campaign with ``fingerprint``."""

    def __init__(self, path: str | os.PathLike[str], fingerprint: str) -> None:
        self.path = Path(path)
        self.fingerprint = fingerprint

    def _refuse(self, why: str) -> CheckpointError:
        return CheckpointError(f"checkpoint {self.path}: {why}; refusing to resume", str(self.path))

    def load(self) -> dict[tuple[str, int], dict[str, np.ndarray]]:
        """Chains already finished, keyed by ``(controller, pass)``; creates the file if new."""
        if not self.path.exists():
            self.path.parent.mkdir(parents=True, exist_ok=True)
            header = {"format": _FORMAT, "fingerprint": self.fingerprint}
            with open(self.path, "w", encoding="utf-8") as f:
                f.write(json.dumps(header) + "\n")
                f.flush()
                os.fsync(f.fileno())
            return {}
        raw = self.path.read_bytes()
        complete = raw[: raw.rfind(b"\n") + 1]
        if len(complete) != len(raw):
            # An interrupted append: drop the partial line so that new lines start clean.
            with open(self.path, "r+b") as f:
                f.truncate(len(complete))
        lines = complete.decode("utf-8", errors="replace").splitlines()
        try:
            header = json.loads(lines[0]) if lines else None
        except json.JSONDecodeError:
            header = None
        if not isinstance(header, dict) or header.get("format") != _FORMAT:
            raise self._refuse("line 1 is not a niasa campaign checkpoint header")
        if header.get("fingerprint") != self.fingerprint:
            raise self._refuse("it was written by a campaign with different settings")
        done: dict[tuple[str, int], dict[str, np.ndarray]] = {}
        for number, line in enumerate(lines[1:], start=2):
            try:
                entry = json.loads(line)
                key, data, digest = entry["key"], entry["data"], entry["sha256"]
                ok = digest == _digest(key, data)
            except (json.JSONDecodeError, KeyError, TypeError):
                ok = False
            if not ok:
                raise self._refuse(f"line {number} is corrupt")
            arrays = {k: np.asarray(v, dtype=np.float64) for k, v in data.items()}
            done[(str(key[0]), int(key[1]))] = arrays
        return done

    def write(self, key: tuple[str, int], result: dict[str, np.ndarray]) -> None:
        """Appends one finished chain and forces it to disk."""
        data = {k: np.asarray(v, dtype=np.float64).tolist() for k, v in result.items()}
        entry = {"key": list(key), "data": data, "sha256": _digest(list(key), data)}
        with open(self.path, "a", encoding="utf-8") as f:
            f.write(json.dumps(entry, allow_nan=True) + "\n")
            f.flush()
            os.fsync(f.fileno())
