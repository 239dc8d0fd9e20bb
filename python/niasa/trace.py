"""The record of one simulation: numpy arrays sampled at the control rate (SI units)."""

from __future__ import annotations

from dataclasses import dataclass
from typing import TYPE_CHECKING, Any, overload

import numpy as np
from numpy.typing import ArrayLike, NDArray

from niasa import _core, _plausible
from niasa._display import eng, html_table
from niasa._plot import figure_and_axes
from niasa.errors import ParameterError

if TYPE_CHECKING:
    import pandas as pd
    from matplotlib.axes import Axes
    from matplotlib.figure import Figure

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


@dataclass(frozen=True, eq=False, repr=False)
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

    def _summary(self) -> list[list[str]]:
        n = len(self)
        dur = float(self.t[-1] - self.t[0]) + (float(self.t[1] - self.t[0]) if n > 1 else 0.0)
        rows = [
            ["samples", f"{n}"],
            ["duration", eng(dur, "s")],
            ["move", eng(float(self.reference[-1] - self.reference[0]) if n else 0.0, "m")],
            ["move end", eng(self.move_end, "s")],
        ]
        if n:
            rows += [
                ["final error", eng(float(self.error[-1]), "m")],
                [
                    "peak |error| after move",
                    eng(float(np.max(np.abs(self.after_move_error()))), "m"),
                ],
            ]
        return rows

    def after_move_error(self) -> NDArray[np.float64]:
        """``error`` from ``move_end`` on [m] (the whole record if the move never ends in it)."""
        keep = self.t >= self.move_end
        return self.error[keep] if np.any(keep) else self.error

    def __repr__(self) -> str:
        if not len(self):
            return "Trace(0 samples)"
        r = dict(self._summary())
        return (
            f"Trace({r['samples']} samples over {r['duration']}, move {r['move']} ending at "
            f"{r['move end']}, final error {r['final error']})"
        )

    def _repr_html_(self) -> str:
        rows = self._summary()
        rows.append(["channels", ", ".join(f"{c} [{_UNITS[c]}]" for c in CHANNELS)])
        return html_table("Trace", rows)

    def _metrics(
        self, tol: float | ArrayLike = 3e-9, ip_tol: float = 3e-9, window: float = 0.5
    ) -> dict[str, Any]:
        try:
            tols = np.atleast_1d(np.asarray(tol, dtype=np.float64)).ravel()
            _plausible.check_value("tol", tols.tolist(), "small_length")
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

    @overload
    def settling_time(self, tol: float) -> float: ...
    @overload
    def settling_time(self, tol: NDArray[np.float64]) -> NDArray[np.float64]: ...
    @overload
    def settling_time(self, tol: ArrayLike) -> float | NDArray[np.float64]: ...
    def settling_time(self, tol: float | ArrayLike) -> float | NDArray[np.float64]:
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

    def info(
        self,
        tolerances: ArrayLike | None = None,
        *,
        in_position_tol: float = 3e-9,
        window: float = 0.5,
    ) -> pd.Series:
        """A one-call summary of the move, like MATLAB's ``stepinfo``, as a pandas Series.

        Entries: ``move_end`` [s]; ``record_after_move`` [s] (a step not settled by then is
        censored there); ``peak_error`` [m] while the move runs; ``overshoot`` [m] past the
        target after it; ``final_error`` [m]; per tolerance ``settling_<tol>`` [s] (NaN: not
        settled within the record), ``settled_<tol>`` and ``entry_<tol>`` [s] (first entry
        into the band); ``in_position_noise`` [m rms] over ``window`` [s] after settling to
        ``in_position_tol`` [m]. ``series.attrs["units"]`` gives each entry's unit.

        Parameters
        ----------
        tolerances : array_like, optional
            Settling tolerances [m]; default the paper's ±3 … ±100 nm.
        in_position_tol : float, default 3e-9
            Band the in-position noise is measured in [m].
        window : float, default 0.5
            In-position window [s].
        """
        import pandas as pd

        from niasa.metrics import DEFAULT_TOLERANCES, tolerance_label

        tols = np.atleast_1d(
            np.asarray(DEFAULT_TOLERANCES if tolerances is None else tolerances, dtype=float)
        ).ravel()
        m = self._metrics(tols, in_position_tol, window)
        data: dict[str, Any] = {
            "move_end": float(self.move_end),
            "record_after_move": float(self.t[-1] - self.move_end) if len(self) else 0.0,
            "peak_error": float(m["peak_error"]),
            "overshoot": float(m["overshoot"]),
            "final_error": float(self.error[-1]) if len(self) else float("nan"),
        }
        units = {k: ("s" if k in ("move_end", "record_after_move") else "m") for k in data}
        for j, tol in enumerate(tols):
            lab = tolerance_label(tol)
            data[f"settling_{lab}"] = float(m["settling"][j])
            data[f"settled_{lab}"] = bool(np.isfinite(m["settling"][j]))
            data[f"entry_{lab}"] = float(m["entry"][j])
            units.update({f"settling_{lab}": "s", f"settled_{lab}": "", f"entry_{lab}": "s"})
        data["in_position_noise"] = float(m["in_position_noise"])
        units["in_position_noise"] = "m"
        out = pd.Series(data, dtype=object, name="info")
        out.attrs["units"] = units
        return out

    def summary(self, tolerances: ArrayLike | None = None) -> pd.DataFrame:
        """:meth:`info` as a one-row DataFrame (the results' shared vocabulary: ``summary()``
        is a DataFrame); ``attrs["units"]`` gives each column's unit."""
        info = self.info(tolerances)
        out = info.to_frame().T.reset_index(drop=True)
        out.attrs["units"] = info.attrs["units"]
        return out

    def __str__(self) -> str:
        """The trace and its :meth:`info` as text."""
        return f"{self!r}\n{self.info().to_string()}"

    def to_pandas(self) -> pd.DataFrame:
        """The channels as a DataFrame indexed by time ``t`` [s], one column per channel named
        as the attribute (``position``, ``error``, …); the SI unit of each column and of the
        index is in ``df.attrs["units"]`` (``{"t": "s", "position": "m", …}``), ``move_end`` [s]
        in ``df.attrs["move_end"]``."""
        import pandas as pd

        data = {c: getattr(self, c) for c in CHANNELS if c != "t"}
        df = pd.DataFrame(data, index=pd.Index(self.t, name="t"))
        df.attrs["units"] = dict(_UNITS)
        df.attrs["move_end"] = float(self.move_end)
        return df

    def plot(
        self,
        ax: Axes | None = None,
        label: str | None = None,
        *,
        after_move: bool = True,
        scale: float = 1e-9,
        **kwargs: Any,
    ) -> Figure:
        """Plot the position error against time from the end of the move; returns the figure.

        Parameters
        ----------
        ax : matplotlib Axes, optional
            Axes to draw on; a new figure otherwise.
        label : str, optional
            Legend text of the curve (a legend is drawn when given).
        after_move : bool, default True
            Time axis relative to ``move_end`` and starting there.
        scale : float, default 1e-9
            Unit of the error axis [m] (1e-9: nanometres).
        **kwargs
            Passed to matplotlib's ``plot`` (e.g. ``color``, ``lw``).
        """
        fig, ax = figure_and_axes(ax)
        t = self.t - self.move_end if after_move else self.t
        keep = t >= 0 if after_move else slice(None)
        unit = {1e-9: "nm", 1e-6: "µm", 1e-3: "mm", 1.0: "m"}.get(scale, f"{scale:g} m")
        ax.plot(t[keep], self.error[keep] / scale, label=label, **kwargs)
        if label is not None:
            ax.legend(fontsize="small")
        ax.set_xlabel("time after move end [s]" if after_move else "time [s]")
        ax.set_ylabel(f"position error [{unit}]")
        ax.grid(True, alpha=0.3)
        return fig
