"""matplotlib, imported on first use (it is an optional dependency: the ``plot`` extra)."""

from __future__ import annotations

from types import ModuleType
from typing import Any

from niasa._extras import require

__all__ = ["figure_and_axes", "place_legend", "pyplot"]


def pyplot() -> ModuleType:
    """``matplotlib.pyplot``, or an ImportError saying how to install it."""
    return require("matplotlib.pyplot", "plot", "plotting")


def figure_and_axes(ax: Any = None, **subplots: Any) -> tuple[Any, Any]:
    """The figure and axes every ``plot`` method draws on: ``ax``'s (the caller's), or new
    ones with matplotlib's constrained layout, which keeps a legend placed outside the axes
    inside the saved image (``savefig`` needs no ``bbox_inches``). Every ``plot`` of niasa
    returns the figure (``fig.axes`` holds the axes)."""
    if ax is not None:
        return ax.figure, ax
    fig, axes = pyplot().subplots(layout="constrained", **subplots)
    return fig, axes


def place_legend(ax: Any, legend: str | None) -> None:
    """The ``legend`` option every ``plot`` method takes: ``"right"`` outside the axes (upper
    left corner against the axes' right edge), ``"best"`` inside, anything else none."""
    if legend == "right":
        ax.legend(fontsize="small", loc="upper left", bbox_to_anchor=(1.01, 1.0), borderaxespad=0)
    elif legend == "best":
        ax.legend(fontsize="small", loc="best")
