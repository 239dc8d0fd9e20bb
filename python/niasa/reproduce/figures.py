"""Figure helpers: matplotlib without a display, saved as PNG into the report directory."""

from __future__ import annotations

from typing import Any

from niasa.reproduce.context import Context
from niasa.reproduce.report import Figure

__all__ = ["new_figure", "save"]


def new_figure(rows: int = 1, cols: int = 1, **kw: Any) -> tuple[Any, Any]:
    """A new figure and axes on the Agg backend (no display needed)."""
    import matplotlib

    matplotlib.use("Agg", force=True)
    import matplotlib.pyplot as plt

    kw.setdefault("figsize", (6.4, 4.0) if rows * cols == 1 else (6.4 * cols, 3.6 * rows))
    return plt.subplots(rows, cols, **kw)


def save(fig: Any, ctx: Context, name: str, caption: str) -> Figure:
    """Saves ``fig`` as ``name`` (PNG) in the output directory and closes it."""
    import matplotlib.pyplot as plt

    fig.tight_layout()
    fig.savefig(ctx.figure_path(name), dpi=100)
    plt.close(fig)
    return Figure(name, caption)
