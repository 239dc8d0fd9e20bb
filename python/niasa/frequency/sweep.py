"""Swept-sine loop transmission of the simulated stage.

:func:`loop_transmission` measures ``L`` on the *nonlinear* simulated stage the way a servo
analyser does on a real drive (paper section 3, Fig. 5; section 8, Figs. 21–25):

1. a sinusoidal force ``d = drive · F_max · sin(2π f t)`` is added to the controller output ``u``
   (before the computational delay and the amplifier), faded in over the first part of the
   record with a raised cosine so the start excites as little transient as possible;
2. the run waits ``settle`` for the transient (rigid body, integrator, friction state) to die;
3. over the next whole number of periods the single-frequency Fourier coefficients ``U``, ``D``
   are correlated out, and since ``u = -L (u + d)``, ``L = -U / (U + D)``.

With friction the loop is not linear, and ``L`` is the describing function of the loop at that
drive: at large drive the stage rolls and the loop is the rigid-body loop; at small drive it stays
in pre-rolling, friction acts as a spring of stiffness about σ, and the loop shows a much lower
bandwidth and a resonance near ``sqrt(σ/m) / 2π``.
"""

from __future__ import annotations

import itertools
import math
import warnings
from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike

from niasa import _checks, _core
from niasa._args import integer
from niasa._parallel import derive_seed, run_parallel, worker_count
from niasa.control import Controller
from niasa.errors import ParameterError
from niasa.frequency.result import LoopTransmission
from niasa.simulation import simulate
from niasa.stage import Stage

__all__ = ["loop_transmission"]

#: Most segments the measurement window is split into for the coherence estimate.
_SEGMENTS = 8


@dataclass(frozen=True)
class _Plan:
    """One frequency's record: ``n_settle`` samples of settling, then ``n_meas`` samples holding
    exactly ``periods`` periods of the excitation at ``freq`` [Hz], in ``segments`` segments of
    whole periods for the coherence; the first ``n_ramp`` samples fade the excitation in."""

    freq: float
    periods: int
    segments: int
    n_settle: int
    n_meas: int
    n_ramp: int


def _plan(f: float, fs: float, settle: float, measure: float, settle_periods: int) -> _Plan:
    # Whole periods in whole samples: N samples hold P periods exactly at f' = P fs / N.
    # At least 1000 samples: the frequency moves by at most 0.5 / 1000 = 0.05 %.
    periods = math.ceil(max(measure * f, 10.0, 1000.0 * f / fs))
    if periods >= 2 * _SEGMENTS:
        periods = _SEGMENTS * math.ceil(periods / _SEGMENTS)
        segments = _SEGMENTS
    else:
        segments = periods  # one period per segment
    n_meas = max(round(periods * fs / f), 2 * periods + 1)
    n_settle = math.ceil(max(settle, settle_periods / f) * fs)
    n_ramp = min(n_settle // 2, math.ceil(2 * fs / f))
    return _Plan(periods * fs / n_meas, periods, segments, n_settle, n_meas, n_ramp)


@dataclass(frozen=True)
class _Point:
    L: complex
    coherence: float
    distortion: float
    saturated: bool


def _measure(
    stage: Stage, controller: Controller, amp: float, plan: _Plan, seed: int, noise: bool
) -> _Point:
    fs = stage.sample_rate
    n = plan.n_settle + plan.n_meas
    k = np.arange(n, dtype=np.float64)
    phase = 2.0 * np.pi * plan.freq / fs * k
    env = np.ones(n)
    if plan.n_ramp > 0:
        env[: plan.n_ramp] = 0.5 - 0.5 * np.cos(np.pi * k[: plan.n_ramp] / plan.n_ramp)
    d = amp * env * np.sin(phase)
    tr = simulate(stage, controller, [0.0], n / fs, seed, noise=noise, injection=d)
    w = slice(plan.n_settle, n)
    u, dd = tr.control[w], d[w]
    basis = np.exp(-1j * phase[w])
    big_u = 2.0 * np.mean(u * basis)
    big_d = 2.0 * np.mean(dd * basis)
    big_w = big_u + big_d
    big_l = -big_u / big_w
    # Distortion: what of u (about its mean) is not the fundamental.
    ac = u - np.mean(u)
    resid = ac - np.real(big_u * np.conj(basis))
    total = float(np.sqrt(np.mean(ac**2)))
    distortion = float(np.sqrt(np.mean(resid**2)) / total) if total > 0 else 0.0
    # Coherence between plant input w = u + d and output u over segments of whole periods.
    edges = np.round(np.linspace(0, plan.n_meas, plan.segments + 1)).astype(int)
    su, sw = [], []
    for a, b in itertools.pairwise(edges):
        bs = basis[a:b]
        su.append(np.mean(u[a:b] * bs))
        sw.append(np.mean((u[a:b] + dd[a:b]) * bs))
    su_a, sw_a = np.array(su), np.array(sw)
    den = np.sum(np.abs(su_a) ** 2) * np.sum(np.abs(sw_a) ** 2)
    coherence = float(np.abs(np.sum(su_a * np.conj(sw_a))) ** 2 / den) if den > 0 else 0.0
    saturated = bool(np.max(np.abs(tr.current[w])) >= stage.current_limit * (1.0 - 1e-12))
    return _Point(complex(big_l), coherence, distortion, saturated)


def loop_transmission(
    stage: Stage,
    controller: Controller,
    drive: float,
    freqs: ArrayLike,
    seed: int = 0,
    *,
    noise: bool = True,
    settle: float = 0.5,
    measure: float = 0.5,
    settle_periods: int = 5,
    workers: int | None = None,
) -> LoopTransmission:
    """Swept-sine loop transmission of the nonlinear simulated stage at one drive amplitude.

    For each frequency a separate simulation of the stage at rest (reference constant at 0)
    injects ``drive · stage.force_limit · sin(2π f t)`` at the controller output, waits out the
    transient, then estimates ``L = -U / (U + D)`` by single-frequency correlation over a whole
    number of periods. Frequencies run in parallel (the interpreter is released during each
    simulation); the result does not depend on ``workers``.

    Parameters
    ----------
    stage : Stage
        The stage, friction included (e.g. :meth:`Stage.als130h`).
    controller : Pid or Niasa
        The controller in the loop.
    drive : float
        Excitation amplitude as a fraction of the amplifier's peak force ``stage.force_limit``
        [-], in (0, 1]; the paper's "% of max output" divided by 100 (0.05 is Fig. 2's 5 %).
    freqs : array_like
        Excitation frequencies [Hz], strictly increasing, in (0, Nyquist). Each is moved by at
        most 0.05 % so that whole periods fill whole samples; the result's ``freqs`` are the
        frequencies used.
    seed : int, default 0
        Base noise seed; frequency ``i`` runs with a seed derived from ``(seed, i)``.
    noise : bool, default True
        Sensor and force noise as in the stage (the paper's measurements are on a noisy drive);
        ``False`` for deterministic, noise-free loops.
    settle : float, default 0.5
        Time waited before measuring [s], at least ``settle_periods`` periods. The slowest
        transient is the integrator's against the pre-rolling stiffness, ``(σ + kP) / kI``,
        about 0.22 s for the factory PID on the default stage (0.12 s for the high-performance
        one); 0.5 s leaves about 10 % (1.5 %) of it, and the correlation over whole periods
        rejects most of what remains.
    measure : float, default 0.5
        Least measurement time [s]; at least ten periods and 1000 samples are always used
        (beyond 16 periods, a multiple of eight: the coherence segments). Longer averages out
        more noise.
    settle_periods : int, default 5
        Least number of excitation periods waited before measuring [-].
    workers : int, optional
        Threads running simulations; by default ``os.cpu_count()``.

    Returns
    -------
    LoopTransmission
        With per-frequency ``coherence`` and ``distortion`` and ``drive`` set.

    Raises
    ------
    ParameterError
        ``drive`` not in (0, 1]; ``freqs`` empty, not increasing, or at or above Nyquist;
        ``settle``, ``measure`` not finite and >= 0; ``seed``, ``workers`` invalid.

    Warns
    -----
    RuntimeWarning
        When the amplifier saturates during a measurement (the estimate then includes the
        saturation; lower ``drive``).

    Examples
    --------
    >>> stage = niasa.Stage.als130h()
    >>> pid = niasa.tunings.factory(stage)
    >>> lt = niasa.loop_transmission(stage, pid, 0.05, np.geomspace(5, 2000, 40))
    >>> lt.crossover_hz, lt.phase_margin_deg  # about 100 Hz; 45 deg (friction adds damping)
    """
    _checks.stage(stage)
    _checks.controller(controller)
    if isinstance(drive, bool) or not isinstance(drive, int | float | np.floating | np.integer):
        raise ParameterError(f"invalid drive = {drive!r}: must be a number", "drive")
    drive = float(drive)
    if not (np.isfinite(drive) and 0.0 < drive <= 1.0):
        raise ParameterError(
            f"invalid drive = {drive:g}: a fraction of the amplifier's peak output "
            f"({stage.force_limit:g} N), must be in (0, 1]",
            "drive",
        )
    f = _checks.frequencies(stage, freqs)
    for name, value in (("settle", settle), ("measure", measure)):
        if not (np.isfinite(value) and value >= 0):
            raise ParameterError(f"invalid {name} = {value} s: must be finite and >= 0", name)
    settle_periods = integer("settle_periods", settle_periods, 0)
    seed = _checks.seed(seed)
    workers = worker_count(workers)

    fs = stage.sample_rate
    plans = [_plan(float(fi), fs, settle, measure, int(settle_periods)) for fi in f]
    for p in plans:
        try:
            _core.record_samples((p.n_settle + p.n_meas) / fs, fs, 18)
        except ParameterError as e:
            raise ParameterError(
                f"invalid freqs: {p.freq:g} Hz needs too long a record ({e})", "freqs"
            ) from None
    if np.any(np.diff([p.freq for p in plans]) <= 0):
        raise ParameterError(
            "invalid freqs: two frequencies are so close (< 0.1 %) that the whole-period "
            "adjustment reorders them",
            "freqs",
        )
    amp = drive * stage.force_limit
    # Longest records first, so the pool's threads finish together.
    order = sorted(range(len(plans)), key=lambda i: -(plans[i].n_settle + plans[i].n_meas))

    def one(i: int) -> _Point:
        return _measure(stage, controller, amp, plans[i], derive_seed(seed, i), noise)

    done = run_parallel(one, order, workers=min(workers, len(plans)))
    points = [pt for _, pt in sorted(zip(order, done, strict=True))]
    saturated = [p.freq for p, pt in zip(plans, points, strict=True) if pt.saturated]
    if saturated:
        warnings.warn(
            f"the amplifier saturated at {len(saturated)} of {len(plans)} frequencies "
            f"(from {min(saturated):.4g} Hz to {max(saturated):.4g} Hz) with drive = {drive:g}; "
            "those estimates include the saturation",
            RuntimeWarning,
            stacklevel=2,
        )
    return LoopTransmission(
        np.array([p.freq for p in plans]),
        np.array([pt.L for pt in points]),
        np.array([pt.coherence for pt in points]),
        np.array([pt.distortion for pt in points]),
        drive,
        fs,
        f"{100 * drive:.3g} % of max output",
    )
