"""Identification with the decaying-sinusoid profile (paper §5.2, Fig. 7, Table 1)."""

from __future__ import annotations

from dataclasses import dataclass
from typing import TYPE_CHECKING, Any

import numpy as np

from niasa import _checks
from niasa._args import integer, real
from niasa._parallel import derive_seed, run_parallel
from niasa.control import Controller
from niasa.errors import ParameterError
from niasa.friction import Dahl, shape_of
from niasa.identify.dahl_fit import DahlFit
from niasa.identify.separation import Separation, friction_from_motion
from niasa.identify.study import StudyResult
from niasa.profiles import DecayingSine, decaying_sine
from niasa.simulation import simulate
from niasa.stage import Stage
from niasa.trace import Trace

if TYPE_CHECKING:
    from numpy.typing import NDArray

    from niasa.variation import DahlDistribution, FrictionDistribution

__all__ = ["IdentificationRun", "identification_run", "max_frequency", "profile_study"]


@dataclass(frozen=True, eq=False, repr=False)
class IdentificationRun:
    """One identification profile executed on a simulated stage, and its identification.

    Attributes
    ----------
    trace : Trace
        The simulated record.
    separation : Separation
        The friction separated from ``trace.measured`` and ``trace.current``.
    fit : DahlFit
        The Dahl fit of the separated friction.
    profile : DecayingSine
        The commanded profile.
    truth : Dahl or None
        The friction the stage was simulated with (``None``: not a Dahl model).
    """

    trace: Trace
    separation: Separation
    fit: DahlFit
    profile: DecayingSine
    truth: Dahl | None

    @property
    def friction(self) -> NDArray[np.float64]:
        """Separated friction force [N] (compare with ``trace.friction``, the true one)."""
        return self.separation.friction

    @property
    def errors(self) -> dict[str, float]:
        """Relative recovery errors ``estimate / truth − 1`` of ``sigma`` and ``fc`` [-]."""
        if self.truth is None:
            return {"sigma": float("nan"), "fc": float("nan")}
        return {
            "sigma": self.fit.sigma / self.truth.sigma - 1.0,
            "fc": self.fit.fc / self.truth.fc - 1.0,
        }

    def __repr__(self) -> str:
        e = self.errors
        return (
            f"IdentificationRun({self.profile.frequency:g} Hz, {self.fit!r}, "
            f"errors: sigma {e['sigma']:+.2%}, fc {e['fc']:+.2%})"
        )

    def _repr_html_(self) -> str:
        from niasa._display import eng, html_table

        e = self.errors
        rows = [
            ["profile", eng(self.profile.frequency, "Hz")],
            ["samples", str(len(self.trace))],
            ["sigma", f"{eng(self.fit.sigma, 'N/m', 4)} (error {e['sigma']:+.2%})"],
            ["fc", f"{eng(self.fit.fc, 'N', 4)} (error {e['fc']:+.2%})"],
            ["rms residual", eng(self.fit.rms, "N")],
        ]
        return html_table("IdentificationRun", rows)


def _check_controller(stage: Any, controller: Any) -> None:
    _checks.stage(stage)
    _checks.controller(controller)


def max_frequency(sample_rate: float, window: int | None = None) -> float:
    """Highest profile frequency [Hz] the separation can follow at ``sample_rate`` [Hz]: half a
    period must span two Savitzky–Golay windows (``window`` samples, default
    :func:`~niasa.identify.separation.default_window`), i.e. ``sample_rate / (4 · window)``
    (118 Hz at 8 kHz with the default 17-sample window; the paper uses 8–32 Hz)."""
    from niasa.identify.separation import default_window

    w = default_window(sample_rate) if window is None else int(window)
    return sample_rate / (4.0 * w)


def _check_frequency(stage: Stage, frequency: Any, window: int | None) -> float:
    f = real("frequency", frequency, "Hz")
    limit = max_frequency(stage.sample_rate, window)
    if not (np.isfinite(f) and 0 < f <= limit):
        raise ParameterError(
            f"invalid frequency = {f} Hz: must be > 0 and at most {limit:.4g} Hz, the highest "
            f"the sample rate ({stage.sample_rate:g} Hz) and the separation's window can carry "
            "(half a period spans two windows)",
            "frequency",
        )
    return f


def identification_run(
    stage: Stage,
    controller: Controller,
    frequency: float,
    amplitude: float = 1e-6,
    decay: float | None = None,
    seed: int = 0,
    *,
    duration: float = 1.0,
    noise: bool = True,
    window: int | None = None,
    **fit_options: Any,
) -> IdentificationRun:
    """Run the identification profile on the simulated stage and identify its friction.

    The decaying sinusoid ``amplitude · exp(−decay·t) · sin(2π·frequency·t)`` is tracked under
    ``controller``; the friction is separated from the *measured* position and the current
    (:func:`~niasa.identify.friction_from_motion`, bias left to the fit), and the Dahl model is
    fitted (:func:`~niasa.identify.fit_dahl`).

    Parameters
    ----------
    stage : Stage
        Simulated stage; its ``friction`` is the truth to recover.
    controller : Pid or Niasa
        Servo controller (the paper: the factory PID).
    frequency : float
        Base frequency of the profile [Hz] (the paper: 8, 16, 32).
    amplitude : float, default 1e-6
        Start amplitude [m] (the paper's 1 µm).
    decay : float, optional
        Decay rate [1/s]; by default the amplitude falls to 1 % over ``duration`` (4.6 1/s for
        1 s), so the record spans rolling friction down to deep pre-rolling.
    seed : int, default 0
        Seed of the simulation noise and of the fit's global search.
    duration : float, default 1.0
        Length of the profile and of the record [s].
    noise : bool, default True
        Simulate with the stage's sensor and force noise.
    window : int, optional
        Savitzky–Golay window [samples] of the separation (default: 2 ms).
    **fit_options
        Passed to :func:`~niasa.identify.fit_dahl` (e.g. ``fit_shape=True``, ``ci="bootstrap"``).

    Returns
    -------
    IdentificationRun
    """
    _check_controller(stage, controller)
    frequency = _check_frequency(stage, frequency, window)
    profile = decaying_sine(amplitude, frequency, decay, duration)
    seed = _checks.seed(seed)
    trace = simulate(stage, controller, profile, duration, seed=seed, noise=noise)
    sep = friction_from_motion(trace.t, trace.measured, trace.current, stage, window=window)
    fit_options.setdefault("seed", seed)
    if stage.friction is not None:
        fit_options.setdefault("shape", shape_of(stage.friction))
    fit = sep.fit(**fit_options)
    truth = stage.friction if isinstance(stage.friction, Dahl) else None
    return IdentificationRun(trace, sep, fit, profile, truth)


def profile_study(
    stage: Stage,
    controller: Controller,
    frequencies: tuple[float, ...] = (8.0, 16.0, 32.0),
    runs: int = 300,
    *,
    amplitude: float = 1e-6,
    decay: float | None = None,
    duration: float = 1.0,
    friction: FrictionDistribution | DahlDistribution | None = None,
    seed: int = 0,
    workers: int | None = None,
    progress: bool | None = None,
    **fit_options: Any,
) -> StudyResult:
    """The paper's Table 1: ``runs`` identification profiles per frequency, each on a stage
    whose true friction is drawn from ``friction``.

    Parameters
    ----------
    stage : Stage
        Simulated stage; its friction's shape factor is kept, sigma and fc are drawn per run.
    controller : Pid or Niasa
        Servo controller (the paper: the factory PID).
    frequencies : tuple of float, default (8.0, 16.0, 32.0)
        Profile base frequencies [Hz].
    runs : int, default 300
        Runs per frequency (the paper: 300).
    amplitude : float, default 1e-6
        Start amplitude [m].
    decay : float, optional
        Decay rate [1/s] (default as :func:`identification_run`).
    duration : float, default 1.0
        Profile and record length [s].
    friction : FrictionDistribution or DahlDistribution, optional
        Distribution of the true friction; default Table 2's relative spread around the
        stage's Dahl model (:class:`niasa.variation.FrictionDistribution`).
    seed : int, default 0
        Base seed: the truth is drawn from it, and run ``j`` simulates and fits with a seed
        derived from ``(seed, j)``; same seed, same result for any ``workers``.
    workers : int, optional
        Threads (the simulation and the fit's cost evaluations release the interpreter);
        default the number of CPUs.
    progress : bool, optional
        Show a tqdm progress bar; default: only on an interactive terminal.
    **fit_options
        Passed to :func:`~niasa.identify.fit_dahl`.

    Returns
    -------
    StudyResult
        ``kind="profile"``, grouped by frequency [Hz].
    """
    from niasa.variation import FrictionDistribution

    _check_controller(stage, controller)
    runs = integer("runs", runs, 1)
    try:
        freqs = [_check_frequency(stage, f, fit_options.get("window")) for f in frequencies]
    except TypeError:
        freqs = []
    if not freqs:
        raise ParameterError(
            f"invalid frequencies = {frequencies!r}: need values > 0 Hz", "frequencies"
        )
    spec = friction if friction is not None else FrictionDistribution()
    shape = shape_of(stage.friction)
    n = runs * len(freqs)
    seed = _checks.seed(seed)
    truth = spec.draw(np.random.default_rng(seed), np.zeros(n), stage.friction)
    group = np.repeat(freqs, runs)

    def one(j: int) -> DahlFit:
        st = stage.replace(friction=Dahl(float(truth[0][j]), float(truth[1][j]), shape))
        r = identification_run(
            st,
            controller,
            float(group[j]),
            amplitude,
            decay,
            derive_seed(seed, j),
            duration=duration,
            **fit_options,
        )
        return r.fit

    fits = run_parallel(one, range(n), workers=workers, progress=progress, desc="profile study")
    return StudyResult._from_runs("profile", group, truth, fits)
