"""Reading and writing motion logs (time, position, motor current) from CSV or NPZ files.

A log is what a servo engineer records on a real stage: sample times, encoder position and
motor current. The identification functions of :mod:`niasa.identify` take it like a simulated
:class:`~niasa.Trace`. Units are declared by the caller (defaults: s, m, A) or by the CSV header
(``position [um]``); nothing is guessed: a conflict, a missing column, a non-finite value,
non-monotonic or irregular time, or values implausible in the declared unit raise
:class:`LogError`, naming the row and column.
"""

from __future__ import annotations

import csv
import math
import os
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import TYPE_CHECKING

import numpy as np
from numpy.typing import ArrayLike, NDArray

from niasa import _log_csv
from niasa._args import finite_real, time_fault
from niasa._files import atomic_path, atomic_write
from niasa._frf import load_frequency_response
from niasa._log_csv import HEADER
from niasa.errors import LogError, ParameterError

if TYPE_CHECKING:
    from niasa.trace import Trace


__all__ = ["UNITS", "Log", "LogError", "load_frequency_response", "load_log", "save_log"]

UNITS: dict[str, dict[str, float]] = {
    "time": {"s": 1.0, "ms": 1e-3, "us": 1e-6, "µs": 1e-6},
    "position": {"m": 1.0, "mm": 1e-3, "um": 1e-6, "µm": 1e-6, "nm": 1e-9, "counts": math.nan},
    "current": {"A": 1.0, "mA": 1e-3},
}
"""Accepted units per quantity, with their factor into SI (``counts``: the ``resolution``
passed to :func:`load_log`, in m/count)."""

# Plausibility limits in SI, beyond which the declared unit is taken to be wrong.
_LIMITS = {"time": ("step", 1e-2), "position": ("abs", 10.0), "current": ("abs", 1e3)}


@dataclass(frozen=True, eq=False, repr=False)
class Log:
    """A measured motion record in SI units.

    Attributes
    ----------
    t : ndarray
        Sample times [s], strictly increasing and regular.
    position : ndarray
        Measured position [m].
    current : ndarray
        Motor current [A].
    source : str
        File it was read from ("" if built in memory).
    """

    t: NDArray[np.float64]
    position: NDArray[np.float64]
    current: NDArray[np.float64]
    source: str = ""

    def __len__(self) -> int:
        return len(self.t)

    @property
    def sample_rate(self) -> float:
        """Sample rate [Hz] (from the median step)."""
        return 1.0 / float(np.median(np.diff(self.t)))

    def __repr__(self) -> str:
        return f"Log({len(self)} samples at {self.sample_rate:g} Hz, source={self.source!r})"

    @classmethod
    def from_trace(cls, trace: Trace) -> Log:
        """What a drive would log of a simulated move: time, measured position, current."""
        return cls(trace.t, trace.measured, trace.current)


def _unit(quantity: str, declared: str | None, header: str | None, column: str, path: str) -> float:
    table = UNITS[quantity]
    if declared is not None and header is not None and declared != header:
        raise LogError(
            f"{path}: column {column!r} declares unit {header!r} but {quantity}_unit="
            f"{declared!r} was given",
            path,
            column,
        )
    unit = declared or header or next(iter(table))
    if unit not in table:
        raise LogError(
            f"{path}: unknown {quantity} unit {unit!r} for column {column!r}; "
            f"use one of {sorted(table)}",
            path,
            column,
        )
    return table[unit]


def _counts(
    raw: NDArray[np.float64],
    unit: str,
    resolution: float | None,
    column: str,
    path: str,
    factor: float,
) -> float:
    """The factor into metres of a position column: ``resolution`` for counts (which must be
    whole numbers), else ``factor``; a ``resolution`` for a column not in counts is refused."""
    if unit != "counts":
        if resolution is not None:
            raise ParameterError(
                f"invalid resolution = {resolution:g} m/count: column {column!r} is in {unit!r},"
                " not counts (declare position_unit='counts' or a 'position [counts]' header)",
                "resolution",
            )
        return factor
    if resolution is None:
        raise ParameterError(
            f"{path}: column {column!r} is in encoder counts: pass resolution= [m/count]",
            "resolution",
        )
    frac = np.flatnonzero(np.isfinite(raw) & (raw != np.round(raw)))
    if frac.size:
        k = int(frac[0])
        raise LogError(
            f"{path}: row {k + 1}, column {column!r}: {raw[k]:g} is not a whole number of "
            "encoder counts; wrong position_unit?",
            path,
            column,
            k + 1,
        )
    return resolution


def _check(quantity: str, values: NDArray[np.float64], column: str, unit: str, path: str) -> None:
    bad = np.flatnonzero(~np.isfinite(values))
    if bad.size:
        k = int(bad[0])
        raise LogError(
            f"{path}: row {k + 1}, column {column!r}: value {values[k]} is not finite",
            path,
            column,
            k + 1,
        )
    kind, hi = _LIMITS[quantity]
    if kind == "abs":
        over = np.flatnonzero(np.abs(values) > hi)
        if over.size:
            k = int(over[0])
            raise LogError(
                f"{path}: row {k + 1}, column {column!r}: |{quantity}| = {abs(values[k]):g} "
                f"{'m' if quantity == 'position' else 'A'} after converting from {unit!r} is "
                f"implausible (> {hi:g}); wrong {quantity}_unit?",
                path,
                column,
                k + 1,
            )


def _check_time(t: NDArray[np.float64], column: str, unit: str, path: str, rel_tol: float) -> None:
    """:func:`niasa._args.time_fault`'s rule, each fault named by file, row and column, and a
    median step plausible for a servo log."""
    fault = time_fault(t, rel_tol)
    what, k, _ = fault if fault is not None else ("", 0, 0.0)
    if what == "short":
        raise LogError(f"{path}: {t.size} data rows, need at least 3", path)
    if what == "order":
        raise LogError(
            f"{path}: row {k + 1}, column {column!r}: time {t[k]:.9g} s does not increase "
            f"(previous row {t[k - 1]:.9g} s)",
            path,
            column,
            k + 1,
        )
    dt = np.diff(t)
    step = float(np.median(dt))
    if not 1e-7 <= step <= 1e-2:
        raise LogError(
            f"{path}: column {column!r}: sample step {step:g} s after converting from {unit!r} "
            f"is implausible for a servo log (1e-7 to 1e-2 s, 100 Hz to 10 MHz); wrong time_unit?",
            path,
            column,
        )
    if what == "irregular":
        raise LogError(
            f"{path}: row {k + 1}, column {column!r}: irregular sampling, step {dt[k - 1]:.6g} s "
            f"against a median of {step:.6g} s (tolerance {rel_tol:g} relative)",
            path,
            column,
            k + 1,
        )


def _read_csv(
    path: str, delimiter: str, wanted: Sequence[str], progress: bool | None
) -> tuple[list[str], dict[str, NDArray[np.float64]]]:
    """The header's fields and the ``wanted`` columns (by name without unit) that exist."""
    try:
        try:
            names, skip = _log_csv.header(path, delimiter)
        except StopIteration:
            raise LogError(f"{path}: empty file, no header row", path) from None
        bare = [_bare(h) for h in names]
        for j, name in enumerate(bare):
            if name in bare[:j]:
                raise LogError(f"{path}: column {name!r} appears twice in the header", path, name)
        used = [bare.index(w) for w in dict.fromkeys(wanted) if w in bare]
        values = _log_csv.read_columns(path, delimiter, names, used, skip, progress)
    except UnicodeDecodeError as e:
        raise LogError(
            f"{path}: not UTF-8 text (byte {e.start}: {e.object[e.start : e.start + 1]!r}); "
            "save the log as UTF-8",
            path,
        ) from None
    except csv.Error as e:
        raise LogError(f"{path}: not a CSV text file ({e})", path) from None
    return names, {bare[j]: v for j, v in zip(used, values, strict=True)}


def _bare(header: str) -> str:
    """A header field's column name, without its ``[unit]``."""
    m = HEADER.match(header)
    return m.group("name") if m else header


def load_log(
    path: str | os.PathLike[str],
    *,
    time: str = "t",
    position: str = "position",
    current: str = "current",
    time_unit: str | None = None,
    position_unit: str | None = None,
    current_unit: str | None = None,
    delimiter: str = ",",
    rel_tol: float = 1e-3,
    time_column: str | None = None,
    position_column: str | None = None,
    current_column: str | None = None,
    resolution: float | None = None,
    progress: bool | None = None,
) -> Log:
    """Read a motion log (CSV with a header row, or NPZ) into SI units.

    Only the three columns used are read (streaming): a log with thousands of other columns
    costs the memory of these three, and the other columns are not checked.

    Parameters
    ----------
    path : str or PathLike
        ``.csv`` (or any text file; lines starting with ``#`` are comments) or ``.npz``.
    time, position, current : str, default "t", "position", "current"
        Column (CSV header) or array (NPZ key) names. A CSV header may carry a unit in brackets,
        ``"position [um]"``; the name is matched without it.
    time_unit : str, optional
        Unit of the time column: ``s`` (default), ``ms``, ``us``; the step must come out between
        1e-7 and 1e-2 s.
    position_unit : str, optional
        Unit of the position column: ``m`` (default), ``mm``, ``um``, ``nm``, or ``counts``
        (encoder counts, whole numbers, converted with ``resolution``); ``|position|`` must
        come out ≤ 10 m.
    current_unit : str, optional
        Unit of the current column: ``A`` (default), ``mA``; ``|current|`` must come out
        ≤ 1000 A.
    delimiter : str, default ","
        CSV field separator.
    rel_tol : float, default 1e-3
        Relative tolerance on the regularity of the sample step [-].
    time_column, position_column, current_column : str, optional
        The same as ``time``, ``position``, ``current`` (the clearer names); give one or the
        other.
    resolution : float, optional
        Encoder resolution [m/count] for a position in ``counts`` (declared by
        ``position_unit="counts"`` or a ``position [counts]`` header); required then, refused
        otherwise. E.g. the ALS-130H's 4 µm / 65536 = 61.03515625e-12 m/count.
    progress : bool, optional
        A progress bar while a CSV is read; default: for files of 64 MiB or more, on an
        interactive terminal.

    Returns
    -------
    Log

    Raises
    ------
    LogError
        Missing file or column, unparsable or non-finite value, conflicting or unknown unit,
        non-increasing or irregular time, implausible magnitudes for the declared unit (the
        message names the row and column).
    """
    p = os.fspath(path)
    for alias, base, default, value in (
        ("time_column", "time", "t", time_column),
        ("position_column", "position", "position", position_column),
        ("current_column", "current", "current", current_column),
    ):
        if value is not None:
            given = {"time": time, "position": position, "current": current}[base]
            if given != default and given != value:
                raise ParameterError(
                    f"invalid {alias} = {value!r}: {base}={given!r} names another column; give "
                    "one of the two",
                    alias,
                )
            if base == "time":
                time = value
            elif base == "position":
                position = value
            else:
                current = value
    if resolution is not None:
        resolution = finite_real("resolution", resolution, "m/count")
        if not resolution > 0:
            raise ParameterError(
                f"invalid resolution = {resolution:g} m/count: must be > 0", "resolution"
            )
        from niasa._plausible import check_value

        check_value("resolution", resolution, "resolution")
    if not Path(p).is_file():
        raise LogError(f"{p}: no such file", p)
    rel_tol = finite_real("rel_tol", rel_tol)
    if not rel_tol > 0:
        raise ParameterError(f"invalid rel_tol = {rel_tol}: must be finite and > 0", "rel_tol")
    header_units: dict[str, str | None] = {}
    columns: dict[str, NDArray[np.float64]] = {}
    if p.lower().endswith(".npz"):
        try:
            with open(p, "rb") as fh, np.load(fh, allow_pickle=False) as z:
                for key in z.files:  # only the used arrays are read
                    m = HEADER.match(key)
                    name = m.group("name") if m else key
                    if name in (time, position, current):
                        columns[name] = np.asarray(z[key], dtype=np.float64).reshape(-1)
                    header_units[name] = m.group("unit") if m else None
        except Exception as e:  # zipfile, numpy format and conversion errors of a bad file
            raise LogError(f"{p}: not a readable NPZ log ({type(e).__name__}: {e})", p) from None
    else:
        header, columns = _read_csv(p, delimiter, (time, position, current), progress)
        for h in header:
            m = HEADER.match(h)
            header_units[_bare(h)] = m.group("unit") if m else None
    out = {}
    for quantity, column, declared in (
        ("time", time, time_unit),
        ("position", position, position_unit),
        ("current", current, current_unit),
    ):
        if column not in columns:
            raise LogError(
                f"{p}: missing column {column!r} ({quantity}); found {sorted(header_units)}",
                p,
                column,
            )
        raw = columns[column]
        factor = _unit(quantity, declared, header_units[column], column, p)
        unit = declared or header_units[column] or next(iter(UNITS[quantity]))
        if quantity == "position":
            factor = _counts(raw, unit, resolution, column, p, factor)
        values = raw * factor
        _check(quantity, values, column, unit, p)
        out[quantity] = (values, column, unit)
    n = {q: v[0].size for q, v in out.items()}
    if len(set(n.values())) != 1:
        raise LogError(f"{p}: columns of different lengths {n}", p)
    t, tcol, tunit = out["time"]
    _check_time(t, tcol, tunit, p, rel_tol)
    return Log(t, out["position"][0], out["current"][0], p)


def save_log(
    path: str | os.PathLike[str],
    t: ArrayLike | Trace | Log,
    position: ArrayLike | None = None,
    current: ArrayLike | None = None,
) -> Path:
    """Write a log as CSV (``t [s]``, ``position [m]``, ``current [A]``, full precision) or NPZ.

    Parameters
    ----------
    path : str or PathLike
        Destination; ``.npz`` writes NumPy arrays, anything else CSV.
    t : array_like, Trace or Log
        Sample times [s]; or a :class:`~niasa.Trace` (its measured position and current are
        written, as a drive would log them) or a :class:`Log`.
    position : array_like, optional
        Position [m] (when ``t`` is an array).
    current : array_like, optional
        Current [A] (when ``t`` is an array).

    Returns
    -------
    pathlib.Path
        The file written (atomically: a failed write leaves the previous file).
    """
    from niasa.trace import Trace

    if isinstance(t, Trace):
        t = Log.from_trace(t)
    if isinstance(t, Log):
        tt, x, i = t.t, t.position, t.current
    else:
        if position is None or current is None:
            raise LogError("save_log: give position and current with a time array", os.fspath(path))
        tt, x, i = (np.asarray(a, dtype=np.float64).reshape(-1) for a in (t, position, current))
    if not tt.size == x.size == i.size:
        raise LogError(f"save_log: lengths differ ({tt.size}, {x.size}, {i.size})", os.fspath(path))
    out = Path(path)
    if out.suffix.lower() == ".npz":
        with atomic_path(out) as tmp:
            np.savez(tmp, **{"t [s]": tt, "position [m]": x, "current [A]": i})  # type: ignore[arg-type]
    else:
        with atomic_write(out, newline="") as fh:
            w = csv.writer(fh)
            w.writerow(["t [s]", "position [m]", "current [A]"])
            w.writerows(
                (repr(float(a)), repr(float(b)), repr(float(c)))
                for a, b, c in zip(tt, x, i, strict=True)
            )
    return out
