"""PID loop shaping on the stage's discrete, friction-free loop.

The plant seen by the controller is the zero-order-hold discretisation of the rigid body
(mass, optional viscous term and current loop) followed by the computational delay, from force
command [N] to measured position [m]. :func:`loop_response` evaluates the exact discrete loop
transmission ``L(e^{jωT}) = C(z) P(z)``; :func:`tune_pid` solves for the proportional and
derivative gains that put ``|L| = 1`` with the requested phase margin at the crossover.
"""

from __future__ import annotations

import warnings

import numpy as np
from numpy.typing import ArrayLike, NDArray
from scipy.signal import cont2discrete, ss2tf

from niasa.controllers import Niasa, Pid
from niasa.errors import ParameterError
from niasa.stage import Stage

__all__ = [
    "closed_loop_poles",
    "controller_response",
    "loop_response",
    "plant_response",
    "tune_pid",
]


def _z(stage: Stage, freqs: ArrayLike) -> NDArray[np.complex128]:
    f = np.asarray(freqs, dtype=np.float64)
    nyquist = 0.5 * stage.sample_rate
    if np.any(~np.isfinite(f)) or np.any(f <= 0) or np.any(f >= nyquist):
        raise ParameterError(
            f"invalid freqs: every frequency must lie in (0, {nyquist:g}) Hz (Nyquist)", "freqs"
        )
    return np.exp(2j * np.pi * f / stage.sample_rate)


def _plant_ss(stage: Stage) -> tuple:
    """ZOH discretisation (A, B, C) of force command [N] -> position [m], without the delay."""
    m, c = stage.mass, stage.viscous
    if stage.current_bandwidth is None:
        a = np.array([[0.0, 1.0], [0.0, -c / m]])
        b = np.array([[0.0], [1.0 / m]])
    else:
        wc = 2 * np.pi * stage.current_bandwidth
        kf = stage.force_constant
        a = np.array([[0.0, 1.0, 0.0], [0.0, -c / m, kf / m], [0.0, 0.0, -wc]])
        b = np.array([[0.0], [0.0], [wc / kf]])
    cm = np.zeros((1, a.shape[0]))
    cm[0, 0] = 1.0
    ad, bd, cd, _, _ = cont2discrete((a, b, cm, np.zeros((1, 1))), stage.period, method="zoh")
    return ad, bd, cd


def plant_response(stage: Stage, freqs: ArrayLike) -> NDArray[np.complex128]:
    """Discrete plant ``P`` from force command [N] to measured position [m] at ``freqs`` [Hz]."""
    z = _z(stage, freqs)
    ad, bd, cd = _plant_ss(stage)
    eye = np.eye(ad.shape[0])
    g = np.array([(cd @ np.linalg.solve(zi * eye - ad, bd))[0, 0] for zi in z.ravel()])
    return g.reshape(z.shape) * z ** (-stage.delay_samples)


def _pid_terms(stage: Stage, pid: Pid, z: NDArray[np.complex128]) -> tuple:
    period = stage.period
    alpha = (
        0.0
        if pid.derivative_cutoff is None
        else np.exp(-2 * np.pi * pid.derivative_cutoff * period)
    )
    integral = period * z / (z - 1.0)
    derivative = (1.0 - alpha) / period * (z - 1.0) / (z - alpha)
    return integral, derivative


def controller_response(stage: Stage, controller: Pid | Niasa, freqs: ArrayLike) -> NDArray:
    """Discrete PID ``C`` [N/m] at ``freqs`` [Hz] (a NIASA controller's base PID)."""
    pid = controller.pid if isinstance(controller, Niasa) else controller
    z = _z(stage, freqs)
    integral, derivative = _pid_terms(stage, pid, z)
    return pid.kp + pid.ki * integral + pid.kd * derivative


def loop_response(stage: Stage, controller: Pid | Niasa, freqs: ArrayLike) -> NDArray:
    """Discrete loop transmission ``L = C P`` of the friction-free loop at ``freqs`` [Hz]."""
    return controller_response(stage, controller, freqs) * plant_response(stage, freqs)


def _solve(stage: Stage, fc: float, pm: float, ti: float, cutoff: float | None) -> tuple:
    probe = Pid(1.0, 0.0, 0.0, derivative_cutoff=cutoff)
    z = _z(stage, [fc])
    integral, derivative = _pid_terms(stage, probe, z)
    target = np.exp(1j * np.deg2rad(-180.0 + pm)) / plant_response(stage, [fc])
    a = 1.0 + integral / ti  # coefficient of kp (ki = kp / ti)
    b = derivative  # coefficient of kd
    mat = np.array([[a.real[0], b.real[0]], [a.imag[0], b.imag[0]]])
    kp, kd = np.linalg.solve(mat, np.array([target.real[0], target.imag[0]]))
    return kp, kd


def tune_pid(
    stage: Stage,
    crossover_hz: float,
    phase_margin_deg: float,
    integral_time: float = 0.01,
    derivative_cutoff: float | None = None,
    kvff: float = 0.0,
    kaff: float = 0.0,
) -> Pid:
    """PID whose discrete loop on ``stage`` crosses over at ``crossover_hz`` with the margin asked.

    The integral gain is tied to the proportional one, ``ki = kp / integral_time`` (the paper's
    ``kI = kP / tau_d``); ``kp`` and ``kd`` then follow exactly from ``L(j2πf_c) = -1·e^{j·PM}``,
    a 2×2 real linear system, evaluated on the discrete loop (ZOH plant, delay, derivative filter).

    Parameters
    ----------
    stage : Stage
        The stage; its friction is ignored (rigid-body loop).
    crossover_hz : float
        Crossover frequency [Hz].
    phase_margin_deg : float
        Phase margin at the crossover [deg].
    integral_time : float, default 0.01
        ``kp / ki`` [s]; the NIASA design time constant tau_d of the paper.
    derivative_cutoff : float, optional
        Derivative low-pass corner [Hz]; by default five times the crossover, at most a quarter
        of the sample rate.
    kvff, kaff : float, default 0.0
        Velocity [N·s/m] and acceleration [N·s²/m] feedforward to attach.

    Raises
    ------
    ParameterError
        When no positive kp, kd meet the target; the message gives the best achievable margin.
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
    pid = Pid(kp, kp / integral_time, kd, derivative_cutoff=derivative_cutoff, kvff=kvff, kaff=kaff)
    _check_crossover(stage, pid, crossover_hz)
    _check_stable(stage, pid, crossover_hz, phase_margin_deg)
    return pid


def _samples(stage: Stage) -> str:
    n = stage.delay_samples
    return f"{n} sample" if n == 1 else f"{n} samples"


def _default_cutoff(stage: Stage, crossover_hz: float) -> float:
    return min(5.0 * crossover_hz, 0.25 * stage.sample_rate)


def _feasible(kp: float, kd: float) -> bool:
    return bool(kp > 0 and kd >= 0)


def _best_margin(stage: Stage, fc: float, ti: float, cutoff: float) -> float | None:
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


def _highest_crossover(stage: Stage, pm: float, ti: float, cutoff: float | None) -> float | None:
    """Highest crossover [Hz] at which ``pm`` is reachable (cutoff fixed, or the default rule)."""

    def ok(fc: float) -> bool:
        c = _default_cutoff(stage, fc) if cutoff is None else cutoff
        return _feasible(*_solve(stage, fc, pm, ti, c))

    grid = np.geomspace(1.0, 0.499 * stage.sample_rate, 200)
    good = [fc for fc in grid if ok(fc)]
    return float(max(good)) if good else None


def _check_crossover(stage: Stage, pid: Pid, crossover_hz: float) -> None:
    """Warn when the loop also crosses unity below the target (which is then not the bandwidth)."""
    f = np.geomspace(crossover_hz / 50, crossover_hz * 0.98, 400)
    mag = np.abs(loop_response(stage, pid, f))
    if np.any(mag < 1.0):
        warnings.warn(
            f"the tuned loop also crosses |L| = 1 below {crossover_hz} Hz",
            RuntimeWarning,
            stacklevel=3,
        )


def closed_loop_poles(stage: Stage, controller: Pid | Niasa) -> NDArray[np.complex128]:
    """Poles (z-plane) of the discrete friction-free closed loop ``1 / (1 + C P)``.

    The roots of ``den_C den_P z^d + num_C num_P`` with the ZOH plant, ``d`` samples of delay and
    the filtered-derivative PID (a NIASA controller's base PID). Inside the unit circle: stable.
    """
    pid = controller.pid if isinstance(controller, Niasa) else controller
    period = stage.period
    ad, bd, cd = _plant_ss(stage)
    num_p, den_p = ss2tf(ad, bd, cd, np.zeros((1, 1)))
    num_p = np.trim_zeros(np.real(num_p[0]), "f")
    alpha = (
        0.0
        if pid.derivative_cutoff is None
        else np.exp(-2 * np.pi * pid.derivative_cutoff * period)
    )
    # C(z) = kp + ki T z/(z-1) + kd (1-alpha)/T (z-1)/(z-alpha), over (z-1)(z-alpha).
    zm1, zma = np.array([1.0, -1.0]), np.array([1.0, -alpha])
    num_c = (
        pid.kp * np.polymul(zm1, zma)
        + pid.ki * period * np.polymul([1.0, 0.0], zma)
        + pid.kd * (1.0 - alpha) / period * np.polymul(zm1, zm1)
    )
    den_c = np.polymul(zm1, zma)
    delay = np.zeros(stage.delay_samples + 1)
    delay[0] = 1.0
    char = np.polyadd(np.polymul(np.polymul(den_c, den_p), delay), np.polymul(num_c, num_p))
    return np.roots(char)


def _check_stable(stage: Stage, pid: Pid, crossover_hz: float, phase_margin_deg: float) -> None:
    """The tuned loop must be a stable discrete closed loop, not only meet the margin."""
    radius = float(np.max(np.abs(closed_loop_poles(stage, pid))))
    if radius >= 1.0:
        raise ParameterError(
            f"invalid phase_margin_deg = {phase_margin_deg} deg: the PID meeting it at "
            f"crossover_hz = {crossover_hz} Hz gives an unstable closed loop (largest pole "
            f"radius {radius:.6f})",
            "phase_margin_deg",
        )
