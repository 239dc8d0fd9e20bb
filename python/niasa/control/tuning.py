"""PID loop shaping on the stage's discrete, friction-free loop (niasa-core's ``linear.rs``).

The plant seen by the controller is the zero-order-hold discretisation of the rigid body
(mass, optional viscous term and current loop) followed by the computational delay, from force
command [N] to measured position [m]. :func:`tune_pid` solves for the proportional and
derivative gains that put ``|L| = 1`` with the requested phase margin at the crossover, then
verifies the result on the same discrete loop: its frequency response (the target must be the
loop's bandwidth, its lowest downward crossover) and its closed-loop poles. Every loop quantity
comes from niasa-core; this module holds only the design rule.

The tuner is generic over the PID class (``Pid.tune`` passes its own ``cls``), so that it needs
no import of the controllers it builds: the controllers depend on it, not the reverse.
"""

from __future__ import annotations

from collections.abc import Callable
from typing import Any, Protocol, TypeVar

import numpy as np

from niasa import _core
from niasa.crossover import bandwidth, crossings
from niasa.errors import ParameterError

__all__ = ["tune_pid"]


class _PidLike(Protocol):
    @property
    def kp(self) -> float: ...
    @property
    def ki(self) -> float: ...
    @property
    def kd(self) -> float: ...


P = TypeVar("P", bound=_PidLike)


def _solve(stage: Any, fc: float, pm: float, ti: float, cutoff: float | None) -> tuple:
    f = np.array([fc], dtype=np.float64)
    integral, derivative = _core.pid_terms(stage, cutoff, f)
    target = np.exp(1j * np.deg2rad(-180.0 + pm)) / _core.plant_response(stage, f)
    a = 1.0 + integral / ti  # coefficient of kp (ki = kp / ti)
    b = derivative  # coefficient of kd
    mat = np.array([[a.real[0], b.real[0]], [a.imag[0], b.imag[0]]])
    kp, kd = np.linalg.solve(mat, np.array([target.real[0], target.imag[0]]))
    return kp, kd


def tune_pid(
    pid_type: Callable[..., P],
    stage: Any,
    crossover_hz: float,
    phase_margin_deg: float,
    integral_time: float = 0.01,
    derivative_cutoff: float | None = None,
    kvff: float = 0.0,
    kaff: float = 0.0,
    ksff: float = 0.0,
) -> P:
    """PID whose discrete loop on ``stage`` crosses over at ``crossover_hz`` with the margin asked.

    The integral gain is tied to the proportional one, ``ki = kp / integral_time`` (the paper's
    ``kI = kP / tau_d``); ``kp`` and ``kd`` then follow exactly from ``L(j2πf_c) = -1·e^{j·PM}``,
    a 2×2 real linear system, evaluated on the discrete loop (ZOH plant, delay, derivative filter).
    The result is then verified on that loop's own frequency response (the target must be its
    lowest downward crossover, within 1 % and 0.5°) and closed-loop poles (all inside the unit
    circle), so a PID is never returned for a loop other than the one asked.

    Parameters
    ----------
    pid_type : type
        The PID class to build (:class:`~niasa.Pid`, or a subclass).
    stage : Stage
        The stage; its friction is ignored (rigid-body loop).
    crossover_hz : float
        Crossover frequency [Hz], below Nyquist.
    phase_margin_deg : float
        Phase margin at the crossover [deg], in (0, 90).
    integral_time : float, default 0.01
        ``kp / ki`` [s]; the NIASA design time constant tau_d of the paper.
    derivative_cutoff : float, optional
        Derivative low-pass corner [Hz]; by default five times the crossover, at most a quarter
        of the sample rate.
    kvff, kaff, ksff : float, default 0.0
        Velocity [N·s/m], acceleration [N·s²/m] and snap [N·s⁴/m] feedforward to attach.

    Raises
    ------
    ParameterError
        ``phase_margin_deg`` when no positive kp, kd meet it at the crossover (the message gives
        the best achievable margin); ``crossover_hz`` when no margin at all is reachable there
        (the message gives the highest crossover reaching the margin asked) or it is at or above
        Nyquist; ``integral_time`` when the solution is unstable or the loop crosses ``|L| = 1``
        below the target (so the target would not be its bandwidth).
    """
    for name, value in (("crossover_hz", crossover_hz), ("integral_time", integral_time)):
        if not (np.isfinite(value) and value > 0):
            raise ParameterError(f"invalid {name} = {value}: must be finite and > 0", name)
    if not (np.isfinite(phase_margin_deg) and 0 < phase_margin_deg < 90):
        raise ParameterError(
            f"invalid phase_margin_deg = {phase_margin_deg} deg: must be in (0, 90)",
            "phase_margin_deg",
        )
    nyquist = 0.5 * stage.sample_rate
    if crossover_hz >= nyquist:
        raise ParameterError(
            f"invalid crossover_hz = {crossover_hz} Hz: must be below the Nyquist frequency "
            f"{nyquist:g} Hz",
            "crossover_hz",
        )
    fixed_cutoff = derivative_cutoff
    if derivative_cutoff is None:
        derivative_cutoff = _default_cutoff(stage, crossover_hz)
    elif not (np.isfinite(derivative_cutoff) and 0 < derivative_cutoff < nyquist):
        raise ParameterError(
            f"invalid derivative_cutoff = {derivative_cutoff} Hz: must be in (0, {nyquist:g})",
            "derivative_cutoff",
        )
    kp, kd = _solve(stage, crossover_hz, phase_margin_deg, integral_time, derivative_cutoff)
    if not _feasible(kp, kd):
        best = _best_margin(stage, crossover_hz, integral_time, derivative_cutoff)
        if best is None:
            top = _highest_crossover(stage, phase_margin_deg, integral_time, fixed_cutoff)
            hint = (
                f"; the highest crossover with {phase_margin_deg} deg is about {top:.4g} Hz"
                if top is not None
                else ""
            )
            raise ParameterError(
                f"invalid crossover_hz = {crossover_hz} Hz: no PID reaches any phase margin "
                f"there with this stage's delay ({_samples(stage)}) and "
                f"derivative_cutoff = {derivative_cutoff:g} Hz{hint}",
                "crossover_hz",
            )
        raise ParameterError(
            f"invalid phase_margin_deg = {phase_margin_deg} deg: not reachable at crossover_hz = "
            f"{crossover_hz} Hz with this stage's delay ({_samples(stage)}) and "
            f"derivative_cutoff = {derivative_cutoff:g} Hz; best achievable margin: "
            f"{best:.1f} deg",
            "phase_margin_deg",
        )
    pid = pid_type(
        kp,
        kp / integral_time,
        kd,
        derivative_cutoff=derivative_cutoff,
        kvff=kvff,
        kaff=kaff,
        ksff=ksff,
    )
    _verify(stage, pid, crossover_hz, phase_margin_deg, integral_time)
    return pid


def _samples(stage: Any) -> str:
    n = stage.delay_samples
    return f"{n} sample" if n == 1 else f"{n} samples"


def _default_cutoff(stage: Any, crossover_hz: float) -> float:
    return min(5.0 * crossover_hz, 0.25 * stage.sample_rate)


def _feasible(kp: float, kd: float) -> bool:
    return bool(kp > 0 and kd >= 0)


def _best_margin(stage: Any, fc: float, ti: float, cutoff: float) -> float | None:
    """Largest phase margin [deg] in (0, 90) that positive kp, kd reach at ``fc``, or None."""
    grid = np.linspace(0.5, 89.5, 179)
    ok = [pm for pm in grid if _feasible(*_solve(stage, fc, pm, ti, cutoff))]
    if not ok:
        return None
    lo, hi = max(ok), min(max(ok) + 0.5, 89.999)
    if _feasible(*_solve(stage, fc, hi, ti, cutoff)):
        return hi
    for _ in range(30):  # the feasible margins form an interval: bisect its upper end
        mid = 0.5 * (lo + hi)
        lo, hi = (mid, hi) if _feasible(*_solve(stage, fc, mid, ti, cutoff)) else (lo, mid)
    return lo


def _highest_crossover(stage: Any, pm: float, ti: float, cutoff: float | None) -> float | None:
    """Highest crossover [Hz] at which ``pm`` is reachable (cutoff fixed, or the default rule)."""

    def ok(fc: float) -> bool:
        c = _default_cutoff(stage, fc) if cutoff is None else cutoff
        return _feasible(*_solve(stage, fc, pm, ti, c))

    grid = np.geomspace(1.0, 0.499 * stage.sample_rate, 200)
    good = [fc for fc in grid if ok(fc)]
    return float(max(good)) if good else None


def _verify(stage: Any, pid: _PidLike, crossover_hz: float, pm: float, ti: float) -> None:
    """Check the tuned PID on the discrete loop itself: stable closed loop, and the target is the
    loop's bandwidth (its lowest downward crossover) with the margin asked."""
    radius = float(np.max(np.abs(_core.closed_loop_poles(stage, pid))))
    if radius >= 1.0:
        raise ParameterError(
            f"invalid integral_time = {ti} s: the PID meeting crossover_hz = {crossover_hz} Hz "
            f"and phase_margin_deg = {pm} deg gives an unstable closed loop (largest pole radius "
            f"{radius:.6f}); lengthen integral_time or lower the margin",
            "integral_time",
        )
    f = np.geomspace(crossover_hz / 100, min(20 * crossover_hz, 0.499 * stage.sample_rate), 2000)
    found = crossings(f, _core.loop_response(stage, pid, f))
    band = bandwidth(found)
    bw, got = (np.nan, np.nan) if band is None else (band.freq_hz, band.phase_margin_deg)
    if not (abs(bw - crossover_hz) <= 0.01 * crossover_hz and abs(got - pm) <= 0.5):
        listed = ", ".join(f"{c.freq_hz:.4g} Hz {c.direction}" for c in found)
        raise ParameterError(
            f"invalid integral_time = {ti} s: the PID with |L| = 1 and {pm} deg at "
            f"crossover_hz = {crossover_hz} Hz is not a loop with that bandwidth (|L| crosses 1 "
            f"at {listed}); lengthen integral_time",
            "integral_time",
        )
