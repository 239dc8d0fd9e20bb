"""matplotlib, imported on first use (it is an optional dependency: the ``plot`` extra)."""

from __future__ import annotations

from types import ModuleType

__all__ = ["pyplot"]


def pyplot() -> ModuleType:
    """``matplotlib.pyplot``, or an ImportError saying how to install it."""
    try:
        import matplotlib.pyplot as plt
    except ImportError as e:
        raise ImportError(
            "plotting needs matplotlib: pip install 'niasa[plot]'", name="matplotlib"
        ) from e
    return plt
