"""Reading a measured frequency response (a servo analyser's or a drive's export) as a
:class:`~niasa.frequency.LoopTransmission`, so that it overlays on a simulated or analytic one.

A CSV with a header row (lines starting with ``#`` are comments): a frequency column and either
``magnitude`` and ``phase`` or ``real`` and ``imag`` columns, optionally ``coherence``. Units go
in brackets in the header, as in motion logs: ``frequency [Hz]`` or ``[rad/s]``, ``magnitude
[dB]`` or ``[abs]``, ``phase [deg]`` or ``[rad]``. Rows are sorted by frequency; duplicate or
non-positive frequencies and non-finite values are refused, naming the row.
"""

from __future__ import annotations

import math
import os
from typing import TYPE_CHECKING

import numpy as np

from niasa._args import finite_real, frequency_fault
from niasa.errors import ParameterError

if TYPE_CHECKING:
    from niasa.frequency.result import LoopTransmission

__all__ = ["FRF_UNITS", "load_frequency_response"]

FRF_UNITS: dict[str, dict[str, float]] = {
    "frequency": {"Hz": 1.0, "rad/s": 1.0 / (2.0 * math.pi)},
    "magnitude": {"dB": math.nan, "abs": 1.0},
    "phase": {"deg": math.pi / 180.0, "rad": 1.0},
}
"""Accepted units per column (``dB`` is converted as 10^(dB/20)), the first the default."""


def load_frequency_response(
    path: str | os.PathLike[str],
    *,
    sample_rate: float,
    label: str | None = None,
    delimiter: str = ",",
) -> LoopTransmission:
    """Read a measured loop transmission ``L`` (the closed loop is ``1 / (1 + L)``) from a CSV.

    Parameters
    ----------
    path : str or PathLike
        CSV file: ``frequency`` and ``magnitude``/``phase`` or ``real``/``imag`` columns
        (optional ``coherence``), units in brackets in the header (defaults Hz, dB, deg).
    sample_rate : float
        Sample rate [Hz] of the loop that was measured (``LoopTransmission.to_control``'s
        ``dt``).
    label : str, optional
        Legend text (default: the file's name).
    delimiter : str, default ","
        Field separator.

    Returns
    -------
    LoopTransmission
        With ``drive`` None, ``distortion`` NaN (not in the file) and ``coherence`` from the
        file or NaN.

    Raises
    ------
    niasa.io.LogError
        Missing file or column, unknown unit, non-numeric or non-finite value, frequencies that
        are not distinct or lie outside ``[1e-9 sample_rate, sample_rate / 2)`` (the frequency
        grid rule of :func:`niasa.linear_loop` and the sweeps).
    """
    import pandas as pd

    from niasa._log_csv import HEADER
    from niasa.errors import LogError
    from niasa.frequency.result import LoopTransmission

    p = os.fspath(path)
    rate = finite_real("sample_rate", sample_rate, "Hz")
    if not rate > 0:
        raise ParameterError(f"invalid sample_rate = {rate} Hz: must be > 0", "sample_rate")
    try:
        df = pd.read_csv(p, sep=delimiter, comment="#", encoding="utf-8-sig", dtype=str)
    except FileNotFoundError:
        raise LogError(f"{p}: no such file", p) from None
    except (OSError, UnicodeDecodeError, ValueError, pd.errors.ParserError) as e:
        raise LogError(f"{p}: not a readable CSV ({type(e).__name__}: {e})", p) from None
    columns: dict[str, tuple[str, str | None]] = {}
    for h in df.columns:
        m = HEADER.match(str(h))
        name = (m.group("name") if m else str(h)).lower()
        columns[name] = (str(h), m.group("unit") if m else None)

    def column(name: str) -> np.ndarray:
        header, unit = columns[name]
        values = pd.to_numeric(df[header].str.strip(), errors="coerce").to_numpy(float)
        bad = np.flatnonzero(~np.isfinite(values))
        if bad.size:
            k = int(bad[0])
            raise LogError(
                f"{p}: row {k + 1}, column {header!r}: {df[header].iloc[k]!r} is not a finite "
                "number",
                p,
                header,
                k + 1,
            )
        table = FRF_UNITS.get(name)
        if table is None:
            return values
        chosen = unit or next(iter(table))
        if chosen not in table:
            raise LogError(
                f"{p}: column {header!r}: unit {chosen!r}; one of {', '.join(table)}", p, header
            )
        factor = table[chosen]
        return 10.0 ** (values / 20.0) if math.isnan(factor) else values * factor

    if "frequency" not in columns:
        raise LogError(f"{p}: missing column 'frequency'; found {list(df.columns)}", p)
    if {"real", "imag"} <= columns.keys():
        big_l = column("real") + 1j * column("imag")
    elif {"magnitude", "phase"} <= columns.keys():
        big_l = column("magnitude") * np.exp(1j * column("phase"))
    else:
        raise LogError(
            f"{p}: need 'magnitude' and 'phase' or 'real' and 'imag' columns; found "
            f"{list(df.columns)}",
            p,
        )
    f = column("frequency")
    order = np.argsort(f, kind="stable")
    f, big_l = f[order], big_l[order]
    fault = frequency_fault(f, rate)
    if fault is not None:
        raise LogError(f"{p}: column 'frequency': {fault}", p, columns["frequency"][0])
    coherence = column("coherence")[order] if "coherence" in columns else np.full(f.size, np.nan)
    return LoopTransmission(
        f,
        big_l,
        coherence,
        np.full(f.size, np.nan),
        None,
        rate,
        label if label is not None else os.path.basename(p),
    )
