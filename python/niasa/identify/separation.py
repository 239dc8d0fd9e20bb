"""Friction separated from motion: force constant × current − mass × acceleration (paper §5.2)."""

from __future__ import annotations

from dataclasses import dataclass
from typing import TYPE_CHECKING, Any

import numpy as np
from numpy.typing import ArrayLike, NDArray
from scipy.signal import savgol_filter

from niasa._args import integer
from niasa._plausible import check_limit
from niasa.errors import ParameterError
from niasa.identify._series import as_series, check_time
from niasa.stage import Stage

if TYPE_CHECKING:
    from niasa.identify.dahl_fit import DahlFit

__all__ = ["WINDOW_TIME", "Separation", "default_window", "friction_from_motion"]

WINDOW_TIME: float = 2e-3
"""Span of the default Savitzky–Golay window [s] (17 samples at 8 kHz).

Why 2 ms: it is short against the identification profile's half-period (16 ms at 32 Hz) and
long enough to average encoder quantisation and sensor noise. It is a trade-off that matters
(measured on the default ALS-130H with its default noise, 8–32 Hz profiles): the smoothed position
also drives the fitted Dahl model, and sensor noise left in it makes spurious micro-reversals
(1.1 ms window: fc +8 %, sigma −4 % at 8 Hz), while a longer window also removes real dither
reversals of the stage (3.1 ms: fc −5 %). At 2 ms the fit is within about 1 % of the truth.
"""


def default_window(sample_rate: float) -> int:
    """Odd Savitzky–Golay window [samples] spanning about :data:`WINDOW_TIME` (at least 5)."""
    half = max(2, round(0.5 * WINDOW_TIME * sample_rate))
    return 2 * half + 1


@dataclass(frozen=True, eq=False, repr=False)
class Separation:
    """Friction separated from a motion record (SI units).

    Attributes
    ----------
    t : ndarray
        Sample times [s].
    position : ndarray
        Position as given (e.g. encoder reading) [m].
    path : ndarray
        Smoothed position [m] (Savitzky–Golay, same window): what the Dahl fit is driven by.
    velocity : ndarray
        Smoothed velocity [m/s].
    acceleration : ndarray
        Smoothed acceleration [m/s²].
    motor_force : ndarray
        Force constant × current, centred on the samples [N].
    friction : ndarray
        Separated friction ``motor_force − mass·acceleration − viscous·velocity − bias`` [N].
    window : int
        Savitzky–Golay window [samples] (polynomial order 3).
    window_time : float
        The window's span ``window / sample_rate`` [s].
    sample_rate : float
        Sample rate of the record [Hz].
    viscous : float
        Viscous coefficient removed [N·s/m].
    bias : float
        Constant force removed [N].
    """

    t: NDArray[np.float64]
    position: NDArray[np.float64]
    path: NDArray[np.float64]
    velocity: NDArray[np.float64]
    acceleration: NDArray[np.float64]
    motor_force: NDArray[np.float64]
    friction: NDArray[np.float64]
    window: int
    window_time: float
    sample_rate: float
    viscous: float
    bias: float

    def __repr__(self) -> str:
        return (
            f"Separation({len(self.t)} samples at {self.sample_rate:g} Hz, window {self.window} "
            f"samples = {self.window_time * 1e3:.3g} ms, viscous {self.viscous:g} N·s/m, "
            f"bias {self.bias:g} N)"
        )

    def _repr_html_(self) -> str:
        from niasa._display import eng, html_table

        rows = [
            ["samples", f"{len(self.t)} at {eng(self.sample_rate, 'Hz')}"],
            ["window", f"{self.window} samples = {eng(self.window_time, 's')}"],
            ["viscous", eng(self.viscous, "N·s/m")],
            ["bias", eng(self.bias, "N")],
        ]
        return html_table("Separation", rows)

    def crop(self, start: float | None = None, stop: float | None = None) -> Separation:
        """The samples with ``start <= t <= stop`` [s] (``None``: no limit)."""
        keep = np.ones(len(self.t), dtype=bool)
        if start is not None:
            keep &= self.t >= start
        if stop is not None:
            keep &= self.t <= stop
        if np.count_nonzero(keep) < 3:
            raise ParameterError(
                f"invalid window [{start}, {stop}] s: fewer than 3 samples of the record", "start"
            )
        arrays = {
            k: getattr(self, k)[keep]
            for k in ("t", "position", "path", "velocity", "acceleration", "motor_force")
        }
        return Separation(
            **arrays,
            friction=self.friction[keep],
            window=self.window,
            window_time=self.window_time,
            sample_rate=self.sample_rate,
            viscous=self.viscous,
            bias=self.bias,
        )

    def fit(self, **options: Any) -> DahlFit:
        """:func:`~niasa.identify.fit_dahl` of :attr:`friction` along :attr:`path`."""
        from niasa.identify.dahl_fit import fit_dahl

        return fit_dahl(self.path, self.friction, **options)


def friction_from_motion(
    t: ArrayLike,
    position: ArrayLike,
    current: ArrayLike,
    stage: Stage,
    *,
    window: int | None = None,
    viscous: float = 0.0,
    bias: float | str = 0.0,
    current_hold: bool = True,
) -> Separation:
    """Separate the friction force from a record of position and motor current.

    ``friction = force_constant · current − mass · acceleration − viscous · velocity − bias``,
    with the acceleration and velocity from a Savitzky–Golay smoothing differentiator (order 3,
    centred, so without lag) whose window follows the sample rate (:data:`WINDOW_TIME`).

    Parameters
    ----------
    t : array_like
        Sample times [s], strictly increasing and regular (relative jitter ≤ 1e-3).
    position : array_like
        Measured position [m] (the encoder reading, not a true state).
    current : array_like
        Motor current [A].
    stage : Stage
        Supplies ``mass`` [kg] and ``force_constant`` [N/A]; its ``current_limit`` [A] only
        checks the log (a :class:`~niasa.UnitWarning` when the current exceeds it).
    window : int, optional
        Savitzky–Golay window [samples], odd and ≥ 5; default :func:`default_window`
        (17 at 8 kHz, 2 ms).
    viscous : float, default 0.0
        Viscous coefficient to remove [N·s/m] (e.g. ``stage.viscous`` when known).
    bias : float or "midrange", default 0.0
        Constant force to remove [N] (an amplifier offset). ``"midrange"`` estimates it as the
        midpoint of the separated force's extremes (exact for a loop reaching ±fc). The default
        removes none and leaves the bias to :func:`~niasa.identify.fit_dahl`, which fits it.
    current_hold : bool, default True
        ``True``: ``current[k]`` is held over ``[t[k], t[k+1])`` (zero-order hold, as the
        simulator and most drives log it), so the force at ``t[k]`` is the mean of ``current[k-1]``
        and ``current[k]``. ``False``: ``current[k]`` is the value at ``t[k]``.

    Returns
    -------
    Separation

    Notes
    -----
    Measured biases (default ALS-130H, 1 µm decaying sine at 8–32 Hz, compared with the true
    friction): the separated force's rms error is about 0.3–0.5 mN without noise and 2 mN with
    the default noise (mostly the stage's own 1.5 mN force noise, which no separation can tell
    from friction); its mean error is below 0.05 mN. Without the current centring
    (``current_hold=False`` on held data) the rms error is two to three times larger.
    """
    if not isinstance(stage, Stage):
        raise ParameterError(f"invalid stage = {stage!r}: must be a niasa.Stage", "stage")
    tt = as_series("t", t, "s")
    x = as_series("position", position, "m", tt.size)
    i = as_series("current", current, "A", tt.size)
    if i.size:
        peak = float(np.max(np.abs(i)))
        check_limit("current", peak, stage.current_limit, "A", "stage.current_limit")
    rate = check_time(tt)
    if window is None:
        window = default_window(rate)
    window = integer("window", window, unit="samples")
    if window < 5 or window % 2 == 0 or window > tt.size:
        raise ParameterError(
            f"invalid window = {window} samples: must be odd, >= 5 and <= {tt.size} (the record)",
            "window",
        )
    if not np.isfinite(viscous):
        raise ParameterError(f"invalid viscous = {viscous} N·s/m: must be finite", "viscous")
    dt = 1.0 / rate
    path = savgol_filter(x, window, 3)
    vel = savgol_filter(x, window, 3, deriv=1, delta=dt)
    acc = savgol_filter(x, window, 3, deriv=2, delta=dt)
    if current_hold:
        ic = np.empty_like(i)
        ic[0] = i[0]
        ic[1:] = 0.5 * (i[1:] + i[:-1])
    else:
        ic = i
    motor = stage.force_constant * ic
    raw = motor - stage.mass * acc - viscous * vel
    if isinstance(bias, str):
        if bias != "midrange":
            raise ParameterError(
                f"invalid bias = {bias!r}: must be a force [N] or 'midrange'", "bias"
            )
        b = 0.5 * (float(np.max(raw)) + float(np.min(raw)))
    else:
        b = float(bias)
        if not np.isfinite(b):
            raise ParameterError(f"invalid bias = {bias} N: must be finite", "bias")
    if not np.any(i):
        raise ParameterError(
            "invalid current: zero at every sample; without a drive force there is no friction "
            "to separate from the inertia",
            "current",
        )
    return Separation(
        t=tt,
        position=x,
        path=path,
        velocity=vel,
        acceleration=acc,
        motor_force=motor,
        friction=raw - b,
        window=window,
        window_time=window * dt,
        sample_rate=rate,
        viscous=float(viscous),
        bias=b,
    )
