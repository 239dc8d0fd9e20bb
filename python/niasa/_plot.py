"""matplotlib, imported on first use (it is an optional dependency: the ``plot`` extra)."""

from __future__ import annotations

from types import ModuleType

from niasa._extras import require

__all__ = ["pyplot"]


def pyplot() -> ModuleType:
    """``matplotlib.pyplot``, or an ImportError saying how to install it."""
    return require("matplotlib.pyplot", "plot", "plotting")
