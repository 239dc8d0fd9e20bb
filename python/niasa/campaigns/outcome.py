"""Outcome classes of a campaign: settled, slow, limit cycle or diverged, read from the records.

A point of a sweep (one controller on one stage) is **settled** when every step settled within
its record at the classification tolerance; otherwise its first unsettled step is re-simulated
alone (its own start, target and drawn friction, the campaign's record, the pass's noise seed)
and its error record after the move is examined by :func:`detect_limit_cycle`:

- **limit_cycle**: the last half of the record holds a sustained oscillation whose excursion
  leaves the band: not decaying (the tail's last quarter's amplitude at least ``max_decay`` of
  the third quarter's), ``|error|`` beyond the tolerance, and either periodic (the
  autocorrelation of the detrended tail has a peak of at least ``min_correlation`` at a lag
  that fits ``min_cycles`` times in the tail) with an amplitude above half the tolerance, or of
  an amplitude above :data:`LARGE` tolerances (an irregular, bounded hunting);
- **diverged**: the simulation diverged (:class:`~niasa.errors.DivergenceError`), or the tail's
  amplitude grows (the later quarter over ``growth`` times the earlier one) beyond the band;
- **slow**: anything else (a creep or a decaying oscillation still outside the band at the end
  of the record: it would settle, later).

The classification is a reading of the records, never a guess from the parameters.
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass
from typing import Any, Literal

import numpy as np
from numpy.typing import ArrayLike

from niasa.errors import ParameterError

__all__ = [
    "OUTCOMES",
    "LimitCycle",
    "classification_job",
    "classify",
    "classify_step",
    "detect_limit_cycle",
]

Outcome = Literal["settled", "slow", "limit_cycle", "diverged"]

OUTCOMES: tuple[str, ...] = ("settled", "slow", "limit_cycle", "diverged")
"""The outcome classes, from best to worst (a sweep's ``outcome_rank`` is the index here)."""

UNSTABLE: frozenset[str] = frozenset({"limit_cycle", "diverged"})
"""The classes beyond the stability boundary of a map."""


@dataclass(frozen=True)
class LimitCycle:
    """What :func:`detect_limit_cycle` read from an error record.

    Attributes
    ----------
    kind : str
        ``"limit_cycle"``, ``"diverged"`` or ``"slow"`` (``"settled"`` when the tail stays in
        the band).
    period : float
        Period of the oscillation [s] (NaN when none is periodic).
    amplitude : float
        Half the peak-to-peak (1st to 99th percentile) of the detrended tail [m].
    correlation : float
        Normalised autocorrelation at ``period`` [-] (NaN when no peak).
    growth : float
        Amplitude of the tail's last quarter over its third quarter [-].
    """

    kind: str
    period: float
    amplitude: float
    correlation: float
    growth: float


LARGE = 10.0
"""A sustained oscillation of more than this many tolerances is a limit cycle even when it is
not periodic enough for the autocorrelation test (an irregular, bounded hunting)."""


def _amplitude(x: np.ndarray) -> float:
    if x.size < 2:
        return 0.0
    lo, hi = np.percentile(x, [1.0, 99.0])
    return 0.5 * float(hi - lo)


def _detrend(x: np.ndarray) -> np.ndarray:
    t = np.arange(x.size, dtype=np.float64)
    slope, offset = np.polyfit(t, x, 1)
    return x - (slope * t + offset)


def detect_limit_cycle(
    error: ArrayLike,
    sample_period: float,
    tolerance: float,
    *,
    min_cycles: float = 3.0,
    min_correlation: float = 0.5,
    max_decay: float = 0.7,
    growth: float = 2.0,
) -> LimitCycle:
    """Classify an error record after a move [m], sampled every ``sample_period`` [s].

    Parameters
    ----------
    error : array_like
        The error after the move [m] (e.g. :meth:`niasa.Trace.after_move_error`).
    sample_period : float
        Its sample period [s].
    tolerance : float
        The settling band's half width [m].
    min_cycles : float, default 3
        Periods that must fit in the tail (the record's last half) for a periodic reading.
    min_correlation : float, default 0.5
        Autocorrelation the period's peak must reach [-] (white noise: about 0).
    max_decay : float, default 0.7
        A cycle's fourth-quarter amplitude is at least this share of its third quarter's.
    growth : float, default 2
        A tail whose amplitude grows by more than this factor between its halves diverges.
    """
    e = np.asarray(error, dtype=np.float64).ravel()
    if not (np.isfinite(sample_period) and sample_period > 0):
        raise ParameterError(
            f"invalid sample_period = {sample_period} s: must be finite and > 0", "sample_period"
        )
    if not (np.isfinite(tolerance) and tolerance > 0):
        raise ParameterError(
            f"invalid tolerance = {tolerance} m: must be finite and > 0", "tolerance"
        )
    if e.size < 16:
        raise ParameterError(
            f"invalid error: {e.size} samples; at least 16 are needed to read a cycle", "error"
        )
    if not np.all(np.isfinite(e)):
        return LimitCycle("diverged", np.nan, np.inf, np.nan, np.inf)
    tail = e[e.size // 2 :]
    x = _detrend(tail)
    half = x.size // 2
    amp = _amplitude(x)
    a_early, a_late = _amplitude(x[:half]), _amplitude(x[half:])
    grow = a_late / a_early if a_early > 0 else (np.inf if a_late > 0 else 1.0)
    out_of_band = float(np.max(np.abs(tail))) > tolerance
    if not out_of_band:
        return LimitCycle("settled", np.nan, amp, np.nan, grow)
    # Autocorrelation (biased, normalised) via the FFT.
    n = x.size
    spec = np.fft.rfft(x, 2 * n)
    acf = np.fft.irfft(spec * np.conj(spec))[:n]
    acf = acf / acf[0] if acf[0] > 0 else np.zeros(n)
    period, corr = np.nan, np.nan
    negative = np.flatnonzero(acf < 0)
    if negative.size:
        first = int(negative[0])
        limit = int(n / min_cycles)
        if first < limit:
            lag = first + int(np.argmax(acf[first:limit]))
            if 0 < lag < limit:
                period, corr = lag * sample_period, float(acf[lag])
    if grow > growth and amp > tolerance:
        return LimitCycle("diverged", period, amp, corr, grow)
    periodic = np.isfinite(corr) and corr >= min_correlation
    sustained = grow >= max_decay
    if sustained and ((periodic and amp > 0.5 * tolerance) or amp > LARGE * tolerance):
        return LimitCycle("limit_cycle", period, amp, corr, grow)
    return LimitCycle("slow", period, amp, corr, grow)


def _step_friction(stage: Any, row: Any) -> Any:
    """The true friction model of one campaign step from its drawn columns."""
    from niasa.friction import Dahl

    nominal = stage.friction
    if nominal is None:
        return None
    if isinstance(nominal, Dahl) and "sigma" in row:
        return Dahl(float(row["sigma"]), float(row["fc"]), nominal.shape)
    return nominal.scaled(float(row["stiffness_scale"]), float(row["force_scale"]))


def classification_job(
    result: Any,
    name: str,
    stage: Any,
    controller: Any,
    move: Any,
    tolerance: float,
) -> tuple[Any, ...] | None:
    """What :func:`classify` re-simulates for controller ``name`` of campaign ``result`` at
    ``tolerance`` [m]: ``(plant, controller, move, duration, seed, tolerance)`` of its first
    unsettled step (plain data, it pickles to any executor), or None when every step settled."""
    from niasa._parallel import derive_seed
    from niasa.campaigns.run import _NOISE
    from niasa.metrics import tolerance_label

    at = result.rows_of(name)
    settled = result.steps[f"settled_{tolerance_label(tolerance)}"].to_numpy(dtype=bool)[at]
    unsettled = np.flatnonzero(~settled)
    if unsettled.size == 0:
        return None
    row = result.steps.iloc[int(at[unsettled[0]])]
    start, target = float(row["start"]), float(row["target"])
    one = dataclasses.replace(move, distance=target - start, start=start)
    record = float(result.settings["record"])
    seed = derive_seed(int(result.settings["seed"]), _NOISE, int(row["pass"]))
    plant = dataclasses.replace(stage, friction=_step_friction(stage, row))
    return plant, controller, one, float(one.duration) + record, seed, float(tolerance)


def classify_step(job: tuple[Any, ...] | None) -> tuple[str, LimitCycle | None]:
    """The outcome class of a :func:`classification_job` (None: settled) and the
    detector's reading: the step re-simulated alone, its error record read by
    :func:`detect_limit_cycle`."""
    from niasa.errors import DivergenceError
    from niasa.simulation import simulate

    if job is None:
        return "settled", None
    plant, controller, one, duration, seed, tolerance = job
    try:
        trace = simulate(plant, controller, one, duration, seed)
    except DivergenceError:
        return "diverged", LimitCycle("diverged", np.nan, np.inf, np.nan, np.inf)
    reading = detect_limit_cycle(trace.after_move_error(), plant.period, tolerance)
    # The step did not settle in the campaign: a tail in the band alone is still "slow".
    kind = "slow" if reading.kind == "settled" else reading.kind
    return kind, dataclasses.replace(reading, kind=kind)


def classify(
    result: Any,
    name: str,
    stage: Any,
    controller: Any,
    move: Any,
    tolerance: float,
) -> tuple[str, LimitCycle | None]:
    """The outcome class of controller ``name`` in campaign ``result`` at ``tolerance`` [m].

    Settled when every step settled; otherwise the first unsettled step is re-simulated alone
    with its drawn friction over the campaign's record, and :func:`detect_limit_cycle` reads
    its error record. Returns the class and the detector's reading (None when settled).
    """
    return classify_step(classification_job(result, name, stage, controller, move, tolerance))
