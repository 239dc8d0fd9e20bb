"""`LoopTransmission`: a loop transmission L(jω) on a frequency grid, measured or analytic.

One result type for both :func:`niasa.loop_transmission` (swept sine on the nonlinear simulated
stage) and :func:`niasa.linear_loop` (the exact discrete loop of the friction-free stage), so the
two can be compared, plotted on one pair of Bode axes and exported alike.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import TYPE_CHECKING, Any, Literal

import numpy as np
from numpy.typing import NDArray

from niasa._plot import figure_and_axes, place_legend
from niasa.crossover import Crossover, bandwidth, crossings
from niasa.errors import ParameterError

if TYPE_CHECKING:
    import control
    import pandas as pd
    from matplotlib.axes import Axes
    from matplotlib.figure import Figure

__all__ = ["Crossover", "LoopTransmission", "Resonance"]


@dataclass(frozen=True)
class Resonance:
    """A local peak of ``|L|``.

    Attributes
    ----------
    freq_hz : float
        Frequency of the peak [Hz] (parabolic interpolation in log-frequency and dB).
    magnitude_db : float
        Peak magnitude [dB].
    prominence_db : float
        Height of the peak above the higher of the two valleys that separate it from higher
        ground [dB] (scipy's ``find_peaks`` prominence).
    """

    freq_hz: float
    magnitude_db: float
    prominence_db: float


@dataclass(frozen=True, eq=False, repr=False)
class LoopTransmission:
    """A loop transmission ``L`` on a frequency grid.

    The sign convention is the servo engineer's: the closed loop is ``1 / (1 + L)``, so a loop
    with phase margin ``PM`` has ``∠L = -180° + PM`` at crossover.

    Attributes
    ----------
    freqs : ndarray
        Frequencies [Hz], increasing. For a measurement, the excitation frequencies actually
        used (each within 0.05 % of the requested one, so that whole periods fill whole samples).
    L : ndarray of complex
        Loop transmission [-] at ``freqs``.
    coherence : ndarray
        Magnitude-squared coherence [-] between the plant input and the controller output over
        the measurement's segments; 1 for an analytic loop. Below about 0.9 noise dominates.
    distortion : ndarray
        Share of the controller output's rms not at the excitation frequency [-]: harmonics
        (friction) and noise; 0 for an analytic loop.
    drive : float or None
        Excitation amplitude as a fraction of the amplifier's peak force [-]; ``None`` for an
        analytic loop.
    sample_rate : float
        Sample rate of the discrete loop [Hz] (for :meth:`to_control`).
    label : str
        Legend text used by :meth:`plot`.
    """

    freqs: NDArray[np.float64]
    L: NDArray[np.complex128]
    coherence: NDArray[np.float64]
    distortion: NDArray[np.float64]
    drive: float | None
    sample_rate: float
    label: str = ""

    def __post_init__(self) -> None:
        f = np.asarray(self.freqs, dtype=np.float64)
        big_l = np.asarray(self.L, dtype=np.complex128)
        if f.ndim != 1 or big_l.shape != f.shape or np.any(np.diff(f) <= 0):
            raise ValueError("freqs must be 1-D and increasing, with one L per frequency")
        object.__setattr__(self, "freqs", f)
        object.__setattr__(self, "L", big_l)
        object.__setattr__(self, "coherence", np.asarray(self.coherence, dtype=np.float64))
        object.__setattr__(self, "distortion", np.asarray(self.distortion, dtype=np.float64))

    def __len__(self) -> int:
        return len(self.freqs)

    def _summary(self) -> list[list[str]]:
        from niasa._display import eng

        n = len(self)
        grid = f"{n} points, {eng(self.freqs[0], 'Hz')} … {eng(self.freqs[-1], 'Hz')}" if n else "0"
        return [
            ["grid", grid],
            ["crossover", eng(self.crossover_hz, "Hz")],
            ["phase margin", f"{self.phase_margin_deg:.3g} deg"],
            ["gain margin", f"{self.gain_margin_db:.3g} dB"],
            ["drive", "analytic" if self.drive is None else f"{100 * self.drive:.3g} % of max"],
            ["min coherence", f"{float(np.min(self.coherence)):.3g}" if n else "-"],
        ]

    def summary(self) -> pd.DataFrame:
        """The grid, crossover, margins, drive and coherence (what the repr shows) as a
        two-column DataFrame, ``quantity`` and ``value``."""
        import pandas as pd

        return pd.DataFrame(self._summary(), columns=["quantity", "value"])

    def __str__(self) -> str:
        """The summary as text."""
        return self.summary().to_string(index=False)

    def __repr__(self) -> str:
        r = dict(self._summary())
        name = f"{self.label!r}, " if self.label else ""
        return (
            f"LoopTransmission({name}{r['grid']}; crossover {r['crossover']}, "
            f"PM {r['phase margin']}, GM {r['gain margin']})"
        )

    def _repr_html_(self) -> str:
        from niasa._display import html_table

        return html_table(f"LoopTransmission {self.label}".strip(), self._summary())

    @property
    def gain_margin_db(self) -> float:
        """Gain margin [dB]: ``-20 log10 |L|`` where ``∠L`` passes through -180° for the first
        time above :attr:`crossover_hz` (linear interpolation in log-frequency between grid
        points); NaN when there is no crossover or no such phase crossing in the grid.

        The low-frequency phase crossings of a PID on a double integrator (conditional
        stability: lowering the gain a lot destabilises it) are left out, as a servo engineer
        reads the margin; ``control.margin(self.to_control())`` reports the smallest of all.
        """
        fc = self.crossover_hz
        if not np.isfinite(fc):
            return float("nan")
        re, im = self.L.real, self.L.imag
        for i in range(len(self) - 1):
            if self.freqs[i + 1] <= fc or not (re[i] < 0 and re[i + 1] < 0):
                continue
            if im[i] == 0 or np.sign(im[i]) != np.sign(im[i + 1]):
                w = 0.0 if im[i] == im[i + 1] else im[i] / (im[i] - im[i + 1])
                mag = np.exp((1 - w) * np.log(abs(self.L[i])) + w * np.log(abs(self.L[i + 1])))
                return float(-20.0 * np.log10(mag))
        return float("nan")

    def _derived(self, values: NDArray[np.complex128], label: str) -> LoopTransmission:
        return LoopTransmission(
            self.freqs, values, self.coherence, self.distortion, self.drive, self.sample_rate, label
        )

    def sensitivity(self) -> LoopTransmission:
        """The sensitivity ``S = 1 / (1 + L)`` on the same grid (as a :class:`LoopTransmission`
        whose ``L`` holds S, so that it plots and exports alike; crossover and margins of it
        mean nothing)."""
        return self._derived(1.0 / (1.0 + self.L), f"S {self.label}".strip())

    def complementary(self) -> LoopTransmission:
        """The complementary sensitivity ``T = L / (1 + L)`` (the closed loop from reference to
        position) on the same grid, like :meth:`sensitivity`."""
        return self._derived(self.L / (1.0 + self.L), f"T {self.label}".strip())

    @property
    def magnitude_db(self) -> NDArray[np.float64]:
        """``20 log10 |L|`` [dB]."""
        return 20.0 * np.log10(np.abs(self.L))

    @property
    def phase_deg(self) -> NDArray[np.float64]:
        """``∠L`` [deg], unwrapped along frequency and shifted so the first point is in
        (-360, 0] — the usual Bode phase of a loop transmission."""
        ph = np.rad2deg(np.unwrap(np.angle(self.L)))
        if ph.size:
            ph = ph - 360.0 * np.ceil(ph[0] / 360.0)
        return ph

    def anchored_phase_deg(self, reference: LoopTransmission | None = None) -> NDArray[np.float64]:
        """``∠L`` [deg] unwrapped with both ends anchored: the lowest frequency in (-360, 0] as
        in :attr:`phase_deg`, the highest on the branch of ``reference``'s phase there.

        Plain unwrapping keeps each step between neighbouring frequencies within ±180°, which
        picks the wrong turn where the phase really falls by about 180° between two grid points
        — across a friction resonance on a coarse sweep — and leaves the rest of the curve a
        whole turn off. At high frequency the loop is the friction-free one (inertia dominates
        the friction's stiffness), so the linear loop of the same controller, on a dense grid,
        knows the branch there. Where the two anchors disagree by ``k`` turns, the ``k`` steps
        closest to a half turn in the offending direction are taken the other way round.

        Parameters
        ----------
        reference : LoopTransmission, optional
            A loop whose phase is known at this loop's highest frequency (e.g.
            :func:`niasa.linear_loop` of the same controller on a dense grid covering it);
            without it, :attr:`phase_deg`.

        Returns
        -------
        ndarray
            Phase [deg] at :attr:`freqs`.

        Raises
        ------
        ParameterError
            ``reference``'s grid does not cover this loop's highest frequency.
        """
        ph = self.phase_deg
        if reference is None or ph.size < 2:
            return ph
        top = self.freqs[-1]
        if not reference.freqs[0] <= top <= reference.freqs[-1]:
            raise ParameterError(
                f"invalid reference: its grid [{reference.freqs[0]:g}, {reference.freqs[-1]:g}]"
                f" Hz does not cover {top:g} Hz",
                "reference",
            )
        ref_top = np.interp(np.log(top), np.log(reference.freqs), reference.phase_deg)
        turns = int(np.round((ph[-1] - ref_top) / 360.0))
        steps = np.diff(ph)
        while turns:
            if turns > 0:  # a turn too high: the largest rise was really a fall
                j = int(np.argmax(steps))
                steps[j] -= 360.0
                turns -= 1
            else:
                j = int(np.argmin(steps))
                steps[j] += 360.0
                turns += 1
        return np.concatenate([ph[:1], ph[0] + np.cumsum(steps)])

    @property
    def crossovers(self) -> list[Crossover]:
        """Every frequency where ``|L|`` passes through 1, with its direction, increasing."""
        return crossings(self.freqs, self.L)

    @property
    def crossover_hz(self) -> float:
        """The lowest downward crossover [Hz]: the bandwidth a servo engineer reads.

        NaN when there is none in the grid, or when ``|L| < 1`` already at the lowest frequency
        (the bandwidth then lies below the sweep; an upward crossing further up, e.g. into a
        friction resonance, is not the bandwidth). :attr:`crossovers` lists every crossing.
        """
        c = bandwidth(self.crossovers)
        return float("nan") if c is None else c.freq_hz

    @property
    def phase_margin_deg(self) -> float:
        """Phase margin at :attr:`crossover_hz` [deg], ``180° + ∠L`` wrapped to (-180, 180];
        NaN when :attr:`crossover_hz` is."""
        c = bandwidth(self.crossovers)
        return float("nan") if c is None else c.phase_margin_deg

    def resonances(self, min_prominence_db: float = 3.0) -> list[Resonance]:
        """Local peaks of ``|L|`` standing at least ``min_prominence_db`` above their valleys.

        Parameters
        ----------
        min_prominence_db : float, default 3.0
            Smallest prominence [dB] that counts as a resonance; 3 dB ignores the ripple of a
            noisy measurement at the default settings.

        Returns
        -------
        list of Resonance
            In increasing frequency.
        """
        from scipy.signal import find_peaks

        mag = self.magnitude_db
        logf = np.log10(self.freqs)
        idx, props = find_peaks(mag, prominence=min_prominence_db)
        out = []
        for i, prom in zip(idx, props["prominences"], strict=True):
            f, peak = 10.0 ** logf[i], mag[i]
            y0, y1, y2 = mag[i - 1 : i + 2]
            x0, x1, x2 = logf[i - 1 : i + 2]
            denom = (x0 - x1) * (x0 - x2) * (x1 - x2)
            if denom != 0:
                # Vertex of the parabola through the three points (log-frequency, dB).
                a = (x2 * (y1 - y0) + x1 * (y0 - y2) + x0 * (y2 - y1)) / denom
                b = (x2**2 * (y0 - y1) + x1**2 * (y2 - y0) + x0**2 * (y1 - y2)) / denom
                c = y0 - a * x0**2 - b * x0
                if a < 0:
                    xv = -b / (2 * a)
                    if x0 <= xv <= x2:
                        f, peak = 10.0**xv, a * xv**2 + b * xv + c
            out.append(Resonance(float(f), float(peak), float(prom)))
        return out

    def to_control(self) -> control.FrequencyResponseData:
        """The data as a python-control ``FrequencyResponseData`` (needs the ``control`` extra).

        Frequencies are converted to rad/s; ``dt`` is the loop's sample period [s]; the system
        is named after :attr:`label` (``"L"`` without one), so that ``control.bode_plot`` and
        ``control.margin`` take it.
        """
        from niasa._extras import require

        control = require("control", "control", "LoopTransmission.to_control")
        return control.frd(
            self.L, 2.0 * np.pi * self.freqs, dt=1.0 / self.sample_rate, name=self.label or "L"
        )

    def to_pandas(self) -> pd.DataFrame:
        """Magnitude, phase, coherence and distortion as a DataFrame indexed by frequency."""
        import pandas as pd

        return pd.DataFrame(
            {
                "magnitude [dB]": self.magnitude_db,
                "phase [deg]": self.phase_deg,
                "coherence [-]": self.coherence,
                "distortion [-]": self.distortion,
            },
            index=pd.Index(self.freqs, name="frequency [Hz]"),
        )

    def plot(
        self,
        axes: Figure | tuple[Axes, Axes] | None = None,
        label: str | None = None,
        *,
        ax: Figure | tuple[Axes, Axes] | None = None,
        mark_crossover: bool = True,
        phase_reference: LoopTransmission | None = None,
        legend: Literal["right", "best"] | None = "right",
        **line_kwargs: Any,
    ) -> Figure:
        """Bode plot: magnitude [dB] above phase [deg] against log frequency [Hz]; returns
        the figure (``fig.axes``: magnitude, phase).

        Pass the returned figure back in to draw a family of curves on one pair of axes, like
        the paper's Figs. 5 and 21–25 (each curve is labelled and the legend is refreshed).

        Parameters
        ----------
        axes : Figure or (Axes, Axes), optional
            A figure returned by ``plot`` (its first two axes) or magnitude and phase axes to
            draw on; a new figure otherwise.
        ax : Figure or (Axes, Axes), optional
            The same as ``axes`` (the name the other results' ``plot`` use).
        label : str, optional
            Legend text; by default :attr:`label`, else the drive in % of max output.
        mark_crossover : bool, default True
            Mark :attr:`crossover_hz` with a dot on the magnitude curve.
        phase_reference : LoopTransmission, optional
            Anchor the phase's high-frequency end on this loop's branch
            (:meth:`anchored_phase_deg`); pass the linear loop of the same controller for a
            measured loop with a resonance on a coarse grid.
        legend : {"right", "best"} or None, default "right"
            ``"right"``: outside the axes, right of the magnitude plot, so that no curve is
            hidden; ``"best"``: matplotlib's choice inside the magnitude axes; None: none.
        **line_kwargs
            Passed to matplotlib's ``plot`` for both curves (e.g. ``color``, ``ls``).

        Returns
        -------
        matplotlib Figure
            With the magnitude and phase axes, in that order.
        """
        axes = axes if axes is not None else ax
        if axes is None:
            fig, (ax_m, ax_p) = figure_and_axes(None, nrows=2, ncols=1, sharex=True, figsize=(7, 6))
            ax_m.set_title("loop transmission")
        else:
            ax_m, ax_p = axes.axes[:2] if hasattr(axes, "savefig") else axes  # type: ignore[union-attr]
            fig = ax_m.figure
        if ax_m.get_xscale() != "log":  # fresh axes, ours or the caller's: dress them once
            ax_m.axhline(0.0, color="0.5", lw=0.8)
            ax_p.axhline(-180.0, color="0.5", lw=0.8)
            ax_m.set_ylabel("magnitude [dB]")
            ax_p.set_ylabel("phase [deg]")
            ax_p.set_xlabel("frequency [Hz]")
            for ax in (ax_m, ax_p):
                ax.set_xscale("log")
                ax.grid(True, which="both", alpha=0.3)
        if label is None:
            label = self.label or (
                f"{100 * self.drive:.3g} % of max output" if self.drive is not None else "linear"
            )
        (line,) = ax_m.plot(self.freqs, self.magnitude_db, label=label, **line_kwargs)
        kwargs = {"color": line.get_color(), **line_kwargs}
        ax_p.plot(self.freqs, self.anchored_phase_deg(phase_reference), **kwargs)
        fc = self.crossover_hz
        if mark_crossover and np.isfinite(fc):
            ax_m.plot([fc], [0.0], "o", color=line.get_color(), ms=4)
        place_legend(ax_m, legend)
        return fig
