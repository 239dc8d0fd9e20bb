"""The record of one simulation: numpy arrays sampled at the control rate (SI units)."""

from __future__ import annotations

from dataclasses import dataclass
from typing import TYPE_CHECKING, Any

import numpy as np
from numpy.typing import ArrayLike, NDArray

from niasa import _core
from niasa._plot import pyplot
from niasa.errors import ParameterError

if TYPE_CHECKING:
    import pandas as pd
    from matplotlib.axes import Axes

__all__ = ["CHANNELS", "Trace"]

CHANNELS: tuple[str, ...] = (
    "t",
    "reference",
    "position",
    "velocity",
    "measured",
    "error",
    "current",
    "control",
    "friction",
    "friction_model",
    "integrator",
)
"""Names of the recorded channels, in order."""

_UNITS = {
    "t": "s",
    "reference": "m",
    "position": "m",
    "velocity": "m/s",
    "measured": "m",
    "error": "m",
    "current": "A",
    "control": "N",
    "friction": "N",
    "friction_model": "N",
    "integrator": "N",
}


@dataclass(frozen=True, eq=False)
class Trace:
    """One simulated move.

    Attributes
    ----------
    t : ndarray
        Sample times ``k / sample_rate`` [s].
    reference : ndarray
        Reference position [m].
    position : ndarray
        True stage position [m].
    velocity : ndarray
        True stage velocity [m/s].
    measured : ndarray
        Encoder reading (noise, then quantisation) [m].
    error : ndarray
        ``reference - measured`` [m]: what the controller sees.
    current : ndarray
        Coil current over the period starting at ``t`` [A].
    control : ndarray
        Controller force command computed at ``t`` [N] (applied after the delay).
    friction : ndarray
        True friction force [N].
    friction_model : ndarray
        NIASA model friction F̂ [N] (0 for a plain PID).
    integrator : ndarray
        Controller integral term [N].
    move_end : float
        Time at which the commanded move ends [s].
    """

    t: NDArray[np.float64]
    reference: NDArray[np.float64]
    position: NDArray[np.float64]
    velocity: NDArray[np.float64]
    measured: NDArray[np.float64]
    error: NDArray[np.float64]
    current: NDArray[np.float64]
    control: NDArray[np.float64]
    friction: NDArray[np.float64]
    friction_model: NDArray[np.float64]
    integrator: NDArray[np.float64]
    move_end: float

    @classmethod
    def _from_core(cls, d: dict[str, Any]) -> Trace:
        return cls(**d)

    def __len__(self) -> int:
        return len(self.t)

    def _metrics(
        self, tol: float | ArrayLike = 3e-9, ip_tol: float = 3e-9, window: float = 0.5
    ) -> dict[str, Any]:
        try:
            tols = np.atleast_1d(np.asarray(tol, dtype=np.float64)).ravel()
        except (TypeError, ValueError, OverflowError):
            raise ParameterError(
                f"invalid tol = {tol!r}: must be real numbers [m]", "tol"
            ) from None
        d = _core.trace_metrics(
            self.t,
            self.error,
            float(self.move_end),
            self.direction,
            np.ascontiguousarray(tols),
            float(ip_tol),
            float(window),
        )
        return {k: np.asarray(v, dtype=np.float64) for k, v in d.items()}

    @staticmethod
    def _shaped(tol: float | ArrayLike, values: NDArray[np.float64]) -> Any:
        return float(values[0]) if np.ndim(tol) == 0 else values.reshape(np.shape(tol))

    @property
    def direction(self) -> float:
        """Direction of the commanded move: sign of ``reference[-1] - reference[0]`` (0 if none)."""
        return float(np.sign(self.reference[-1] - self.reference[0])) if len(self) else 0.0

    def settling_time(self, tol: float | ArrayLike) -> Any:
        """Time [s] from ``move_end`` until ``|error|`` stays within ``tol`` [m] to the end.

        NaN where the error is still outside the band at the last sample (not settled within
        the record); see :meth:`settled`. Returns a float for a scalar ``tol``, else an array.
        """
        return self._shaped(tol, self._metrics(tol)["settling"])

    def settled(self, tol: float | ArrayLike) -> Any:
        """Whether the error settled within ``tol`` [m] inside the record."""
        s = self.settling_time(tol)
        return bool(np.isfinite(s)) if np.ndim(s) == 0 else np.isfinite(s)

    def entry_time(self, tol: float | ArrayLike) -> Any:
        """Time [s] from ``move_end`` until ``|error|`` first enters ±``tol`` [m] (NaN: never)."""
        return self._shaped(tol, self._metrics(tol)["entry"])

    def in_position_noise(self, window: float = 0.5, tol: float = 3e-9) -> float:
        """RMS position error [m] over ``window`` [s] from the moment the error settles to
        ±``tol`` [m] (the paper's Table 3: 0.5 s after settling to ±3 nm).

        NaN when the error never settles or the record ends before the window does.
        """
        return float(self._metrics(tol, tol, window)["in_position_noise"])

    def overshoot(self) -> float:
        """Largest excursion [m] past the target after ``move_end`` (0 if none)."""
        return float(self._metrics()["overshoot"])

    def peak_error(self) -> float:
        """Largest ``|error|`` [m] while the move runs (before ``move_end``)."""
        return float(self._metrics()["peak_error"])

    def to_pandas(self) -> pd.DataFrame:
        """The channels as a DataFrame indexed by time [s] (needs pandas)."""
        import pandas as pd

        data = {f"{c} [{_UNITS[c]}]": getattr(self, c) for c in CHANNELS if c != "t"}
        return pd.DataFrame(data, index=pd.Index(self.t, name="t [s]"))

    def plot(self, ax: Axes | None = None, *, after_move: bool = True, scale: float = 1e-9) -> Axes:
        """Plot the position error against time from the end of the move.

        Parameters
        ----------
        ax : matplotlib Axes, optional
            Axes to draw on; a new figure otherwise.
        after_move : bool, default True
            Time axis relative to ``move_end`` and starting there.
        scale : float, default 1e-9
            Unit of the error axis [m] (1e-9: nanometres).
        """
        plt = pyplot()
        if ax is None:
            _, ax = plt.subplots()
        t = self.t - self.move_end if after_move else self.t
        keep = t >= 0 if after_move else slice(None)
        unit = {1e-9: "nm", 1e-6: "µm", 1e-3: "mm", 1.0: "m"}.get(scale, f"{scale:g} m")
        ax.plot(t[keep], self.error[keep] / scale)
        ax.set_xlabel("time after move end [s]" if after_move else "time [s]")
        ax.set_ylabel(f"position error [{unit}]")
        ax.grid(True, alpha=0.3)
        return ax
