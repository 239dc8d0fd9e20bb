"""Conversion of public arguments before they reach niasa-core (errors name the argument)."""

from __future__ import annotations

from typing import Any

import numpy as np
from numpy.typing import NDArray

from niasa.errors import ParameterError

__all__ = ["finite_real", "floats", "real"]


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
