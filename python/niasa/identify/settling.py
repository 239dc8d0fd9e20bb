"""Identification from the settling phase of a point-to-point move (paper §6.3, Table 2)."""

from __future__ import annotations

from dataclasses import dataclass
from typing import TYPE_CHECKING, Any

import numpy as np

from niasa import _checks
from niasa._args import integer
from niasa._parallel import derive_seed, run_parallel
from niasa.errors import ParameterError
from niasa.friction import Dahl, shape_of
from niasa.identify._series import motion_channels
from niasa.identify.dahl_fit import DahlFit
from niasa.identify.separation import Separation, friction_from_motion
from niasa.identify.study import StudyResult
from niasa.profiles import point_to_point
from niasa.simulation import simulate
from niasa.stage import Stage
from niasa.trace import Trace

if TYPE_CHECKING:
    from niasa.control import Controller
    from niasa.io import Log
    from niasa.variation import DahlDistribution, FrictionDistribution

__all__ = ["SettlingIdentification", "from_settling", "settling_study"]

DEFAULT_LENGTH: float = 0.1
"""Default length of the settling data fitted [s]: the first 100 ms after the move, which hold
the large post-move reversals; later data is sub-nanometre dither (see :func:`from_settling`)."""


@dataclass(frozen=True, eq=False, repr=False)
class SettlingIdentification:
    """Friction identified from settling data.

    Attributes
    ----------
    separation : Separation
        The separated friction over the fitted interval.
    fit : DahlFit
        The Dahl fit.
    start : float
        Start of the fitted interval [s] (the end of the commanded move).
    stop : float
        End of the fitted interval [s].
    """

    separation: Separation
    fit: DahlFit
    start: float
    stop: float

    @property
    def friction(self) -> Any:
        """Separated friction over the interval [N]."""
        return self.separation.friction

    def __repr__(self) -> str:
        return f"SettlingIdentification([{self.start:.4g}, {self.stop:.4g}] s, {self.fit!r})"

    def _repr_html_(self) -> str:
        return self.fit._repr_html_().replace(
            "DahlFit", f"SettlingIdentification [{self.start:.4g}, {self.stop:.4g}] s: DahlFit", 1
        )


def from_settling(
    trace: Trace | Log,
    stage: Stage,
    *,
    start: float | None = None,
    length: float = DEFAULT_LENGTH,
    window: int | None = None,
    viscous: float = 0.0,
    bias: float | str = 0.0,
    **fit_options: Any,
) -> SettlingIdentification:
    """Identify Dahl friction from the settling that follows a move.

    The friction is separated over the whole record (so the smoothing differentiator has no edge
    at the start of settling), then the interval ``[start, start + length]`` is fitted.

    Parameters
    ----------
    trace : Trace or Log
        A simulated move (its measured position and current are used) or a measured log.
    stage : Stage
        Supplies ``mass`` [kg] and ``force_constant`` [N/A].
    start : float, optional
        Start of settling [s]; default ``trace.move_end`` (required for a log).
    length : float, default 0.1
        Length of the fitted interval [s] (:data:`DEFAULT_LENGTH`).
    window : int, optional
        Savitzky–Golay window [samples] (default 2 ms).
    viscous : float, default 0.0
        Viscous coefficient to remove [N·s/m].
    bias : float or "midrange", default 0.0
        Constant force to remove [N] before the fit (which fits a bias anyway).
    **fit_options
        Passed to :func:`~niasa.identify.fit_dahl`.

    Returns
    -------
    SettlingIdentification

    Notes
    -----
    Measured in simulation (default ALS-130H with its default noise, factory PID, 5 mm at
    1 m/s²): settling identification is biased, sigma low by about 10–20 % in a typical run,
    and it varies from run to run much more than the profile method. The separation is not the
    cause (fitting the *true* friction along the smoothed measured path gives the same error;
    along the true position it is within 1 %): while settling the stage dithers in pre-rolling
    by fractions of a nanometre, the size of the sensor noise, and the measured path cannot
    show which of those micro-reversals are real. Longer intervals add more such dither.
    """
    t, _, _ = motion_channels(trace)
    if start is None:
        if not isinstance(trace, Trace):
            raise ParameterError(
                "invalid start = None: give the time [s] at which settling starts (a log has no "
                "move_end)",
                "start",
            )
        start = float(trace.move_end)
    if not (np.isfinite(start) and t[0] <= start < t[-1]):
        raise ParameterError(
            f"invalid start = {start} s: must lie within the record [{t[0]}, {t[-1]}] s", "start"
        )
    if not (np.isfinite(length) and length > 0):
        raise ParameterError(f"invalid length = {length} s: must be finite and > 0", "length")
    t, x, i = motion_channels(trace)
    sep = friction_from_motion(t, x, i, stage, window=window, viscous=viscous, bias=bias)
    stop = min(start + length, float(t[-1]))
    part = sep.crop(start, stop)
    if stage.friction is not None:
        fit_options.setdefault("shape", shape_of(stage.friction))
    return SettlingIdentification(part, part.fit(**fit_options), start, stop)


def settling_study(
    stage: Stage,
    controller: Controller,
    runs: int = 250,
    *,
    distance: float = 5e-3,
    accel: float = 1.0,
    settle: float = 0.3,
    length: float = DEFAULT_LENGTH,
    friction: FrictionDistribution | DahlDistribution | None = None,
    seed: int = 0,
    workers: int | None = None,
    progress: bool | None = None,
    **fit_options: Any,
) -> StudyResult:
    """The paper's Table 2 (step tests): ``runs`` moves, each on a stage whose true friction is
    drawn from ``friction``, identified from their settling with :func:`from_settling`.

    Moves alternate direction five at a time, as the paper's 5 up, 5 back passes.

    Parameters
    ----------
    stage : Stage
        Simulated stage; its friction's shape factor is kept, sigma and fc are drawn per run.
    controller : Pid or Niasa
        Servo controller (the paper: the factory PID).
    runs : int, default 250
        Number of moves (the paper: 250).
    distance : float, default 5e-3
        Move distance [m] (the paper: 5 mm).
    accel : float, default 1.0
        Move acceleration [m/s²] (the paper's first experiment: 1 m/s²).
    settle : float, default 0.3
        Record length after the move [s] (at least ``length``).
    length : float, default 0.1
        Settling interval fitted [s].
    friction : FrictionDistribution or DahlDistribution, optional
        Distribution of the true friction; default Table 2's relative spread around the
        stage's Dahl model.
    seed : int, default 0
        Base seed (truth drawn from it; run ``j`` uses a seed derived from ``(seed, j)``).
    workers : int, optional
        Threads; default the number of CPUs. Results do not depend on it.
    progress : bool, optional
        Show a tqdm progress bar; default: only on an interactive terminal.
    **fit_options
        Passed to :func:`~niasa.identify.fit_dahl`.

    Returns
    -------
    StudyResult
        ``kind="settling"``, grouped by the move distance [m].
    """
    from niasa.variation import FrictionDistribution

    _checks.stage(stage)
    _checks.controller(controller)
    runs = integer("runs", runs, 1)
    if not (np.isfinite(settle) and settle >= length):
        raise ParameterError(f"invalid settle = {settle} s: must be >= length", "settle")
    spec = friction if friction is not None else FrictionDistribution()
    shape = shape_of(stage.friction)
    seed = _checks.seed(seed)
    truth = spec.draw(np.random.default_rng(seed), np.zeros(runs), stage.friction)

    def one(j: int) -> DahlFit:
        st = stage.replace(friction=Dahl(float(truth[0][j]), float(truth[1][j]), shape))
        sign = 1.0 if (j // 5) % 2 == 0 else -1.0
        move = point_to_point(sign * distance, accel)
        s = derive_seed(seed, j)
        trace = simulate(st, controller, move, move.duration + settle, seed=s)
        return from_settling(trace, st, length=length, seed=s, **fit_options).fit

    fits = run_parallel(one, range(runs), workers=workers, progress=progress, desc="settling study")
    return StudyResult._from_runs("settling", np.full(runs, abs(distance)), truth, fits)
