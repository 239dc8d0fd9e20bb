"""Conversion of public arguments before they reach niasa-core (errors name the argument)."""

from __future__ import annotations

import math
from typing import Any

import numpy as np
from numpy.typing import NDArray

from niasa.errors import ParameterError

__all__ = ["finite_real", "floats", "frequency_fault", "integer", "real", "time_fault"]


def real(name: str, value: Any, unit: str = "") -> float:
    """``value`` as a float, or :class:`ParameterError` naming ``name`` and its ``unit``.

    Numbers (Python, numpy scalars, 0-d arrays) are accepted; strings, even numeric ones,
    booleans and anything else are refused: ``Dahl("8.66e6", 0.64)`` is a mistake, not a
    stiffness, and ``mass = true`` in a stage file is not 1 kg.
    """
    if not isinstance(value, str | bytes | bytearray | bool | np.bool_) and not (
        isinstance(value, np.ndarray) and (value.ndim > 0 or value.dtype == np.bool_)
    ):
        try:
            return float(value)
        except (TypeError, ValueError, OverflowError):
            pass
    shown = repr(value) if len(repr(value)) <= 60 else f"{type(value).__name__} object"
    where = f" [{unit}]" if unit else ""
    raise ParameterError(f"invalid {name} = {shown}: must be a real number{where}", name)


def integer(
    name: str, value: Any, low: int | None = None, high: int | None = None, unit: str = ""
) -> int:
    """``value`` as an ``int`` in ``[low, high]`` (either bound optional), or
    :class:`ParameterError` naming ``name`` and its ``unit``: the one integer check.

    Python and numpy integers are accepted; booleans, floats (even integral ones) and strings
    are refused.
    """
    ok = not isinstance(value, bool | np.bool_) and isinstance(value, int | np.integer)
    if ok and (low is None or value >= low) and (high is None or value <= high):
        return int(value)
    bounds = (
        f" in [{low}, {high}]"
        if low is not None and high is not None
        else f" >= {low}"
        if low is not None
        else f" <= {high}"
        if high is not None
        else ""
    )
    where = f" [{unit}]" if unit else ""
    raise ParameterError(f"invalid {name} = {value!r}{where}: must be an integer{bounds}", name)


def floats(name: str, values: Any, unit: str = "") -> NDArray[np.float64]:
    """``values`` as a contiguous flat float64 array, or :class:`ParameterError` naming it."""
    if not isinstance(values, str | bytes | bytearray):
        try:
            return np.ascontiguousarray(values, dtype=np.float64).reshape(-1)
        except (TypeError, ValueError, OverflowError):
            pass
    where = f" [{unit}]" if unit else ""
    raise ParameterError(f"invalid {name}: not an array of real numbers{where}", name)


def finite_real(name: str, value: Any, unit: str = "") -> float:
    """:func:`real`, and finite."""
    v = real(name, value, unit)
    if not np.isfinite(v):
        where = f" {unit}" if unit else ""
        raise ParameterError(f"invalid {name} = {v}{where}: must be finite", name)
    return v


def time_fault(t: NDArray[np.float64], rel_tol: float) -> tuple[str, int, float] | None:
    """The time axis rule, stated once: at least 3 samples, strictly increasing, regular within
    ``rel_tol`` of the median step. ``None`` when ``t`` [s] obeys it, else ``(fault, k, step)``:
    ``"short"``, ``"order"`` (``t[k] <= t[k-1]``) or ``"irregular"`` (``t[k] - t[k-1]`` off
    the median ``step`` [s])."""
    if t.size < 3:
        return "short", 0, math.nan
    dt = np.diff(t)
    bad = np.flatnonzero(dt <= 0)
    if bad.size:
        return "order", int(bad[0]) + 1, math.nan
    step = float(np.median(dt))
    irregular = np.flatnonzero(np.abs(dt - step) > rel_tol * step)
    if irregular.size:
        return "irregular", int(irregular[0]) + 1, step
    return None


def frequency_fault(f: NDArray[np.float64], sample_rate: float) -> str | None:
    """The frequency grid rule, stated once: a non-empty 1-D grid [Hz], strictly increasing,
    every frequency in ``[1e-9 f_s, f_s / 2)`` (below the lower bound ``z = exp(2πjf/f_s)`` is 1
    to double precision; the discrete loop ends at Nyquist). ``None`` when ``f`` obeys it, else
    what is wrong."""
    nyquist = 0.5 * sample_rate
    lowest = 1e-9 * sample_rate
    if f.ndim != 1 or f.size == 0:
        return "must be a non-empty 1-D array of Hz"
    ok = np.isfinite(f) & (f >= lowest) & (f < nyquist)
    if not np.all(ok):
        return (
            f"{f[~ok][0]:g} Hz; every frequency must lie in [{lowest:g}, {nyquist:g}) Hz "
            "(1e-9 of the sample rate up to the Nyquist frequency)"
        )
    if np.any(np.diff(f) <= 0):
        return "frequencies must be distinct and strictly increasing"
    return None
