"""Argument checks shared by the identification functions (errors name the array and index)."""

from __future__ import annotations

from typing import Any

import numpy as np
from numpy.typing import ArrayLike, NDArray

from niasa._args import time_fault
from niasa.errors import ParameterError

__all__ = ["as_series", "check_time", "motion_channels"]


def as_series(name: str, values: ArrayLike, unit: str, n: int | None = None) -> NDArray[np.float64]:
    """``values`` as a contiguous 1-D float array, finite, of length ``n`` if given."""
    try:
        a = np.ascontiguousarray(values, dtype=np.float64)
    except (TypeError, ValueError):
        raise ParameterError(f"invalid {name}: not an array of numbers [{unit}]", name) from None
    if a.ndim != 1:
        raise ParameterError(f"invalid {name}: must be 1-D, got shape {a.shape}", name)
    if n is not None and a.size != n:
        raise ParameterError(f"invalid {name}: {a.size} samples, expected {n}", name)
    bad = np.flatnonzero(~np.isfinite(a))
    if bad.size:
        k = int(bad[0])
        raise ParameterError(
            f"invalid {name}[{k}] = {a[k]} {unit}: must be finite ({bad.size} such samples)", name
        )
    return a


def check_time(t: NDArray[np.float64], rel_tol: float = 1e-3) -> float:
    """Checks that ``t`` [s] is strictly increasing and regularly sampled; returns the rate [Hz]."""
    fault = time_fault(t, rel_tol)
    if fault is None:
        return 1.0 / float(np.median(np.diff(t)))
    what, k, step = fault
    if what == "short":
        raise ParameterError(f"invalid t: {t.size} samples, need at least 3", "t")
    if what == "order":
        raise ParameterError(
            f"invalid t[{k}] = {t[k]} s: time must increase strictly (t[{k - 1}] = {t[k - 1]} s)",
            "t",
        )
    raise ParameterError(
        f"invalid t[{k}] = {t[k]} s: irregular sampling, step {t[k] - t[k - 1]} s against a "
        f"median of {step} s (tolerance {rel_tol:g} relative); resample first",
        "t",
    )


def motion_channels(record: Any) -> tuple[NDArray[np.float64], ...]:
    """``(t [s], measured position [m], current [A])`` of a :class:`~niasa.Trace` or a log."""
    from niasa.io import Log
    from niasa.trace import Trace

    if isinstance(record, Trace):
        return record.t, record.measured, record.current
    if isinstance(record, Log):
        return record.t, record.position, record.current
    raise ParameterError(
        f"invalid record = {type(record).__name__}: must be a niasa.Trace or a niasa.io.Log",
        "trace",
    )
