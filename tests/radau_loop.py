"""The sampled PID loop of ``niasa.simulate`` around a bristle friction model, integrated by
scipy's Radau between samples: the independent computation the LuGre and elastoplastic plants
are checked against (tests/test_lugre.py, tests/test_elastoplastic.py)."""

from __future__ import annotations

from collections.abc import Callable

import niasa
import numpy as np
from scipy.integrate import solve_ivp


def radau_closed_loop(
    model: niasa.LuGre | niasa.Elastoplastic,
    dz: Callable[[float, float], float],
    pid: niasa.Pid,
    reference: np.ndarray,
    stage: niasa.Stage,
) -> np.ndarray:
    """Positions [m] at the samples of ``reference`` [m]: measure x(kT), PID on the error, one
    sample of delay, zero-order hold, around the plant ``m v' = F - (σ0 z + σ1 z' + σ2 v)`` with
    the bristle rate ``z' = dz(z, v)`` [m/s] written out by the caller (the model's own ODE),
    Radau at rtol 1e-10 between samples."""
    t_s, m = stage.period, stage.mass
    alpha = np.exp(-2 * np.pi * pid.derivative_cutoff * t_s) if pid.derivative_cutoff else 0.0
    kd_gain = pid.kd * (1 - alpha) / t_s

    def rhs(_t: float, y: np.ndarray, force: float) -> list[float]:
        _, v, z = y
        rate = dz(z, v)
        friction = model.sigma0 * z + model.sigma1 * rate + model.sigma2 * v
        return [v, (force - friction) / m, rate]

    y = np.array([reference[0], 0.0, 0.0])
    integral = derivative = 0.0
    prev_e = reference[0] - y[0]
    held = 0.0  # the delay line starts at the integral (0)
    out = np.empty(reference.size)
    for k, r in enumerate(reference):
        out[k] = y[0]
        e = r - y[0]
        integral += pid.ki * t_s * e
        derivative = alpha * derivative + kd_gain * (e - prev_e)
        prev_e = e
        u = pid.kp * e + integral + derivative
        applied, held = held, u
        sol = solve_ivp(
            rhs,
            (0.0, t_s),
            y,
            method="Radau",
            args=(applied,),
            rtol=1e-10,
            atol=[1e-15, 1e-12, 1e-16],
        )
        y = sol.y[:, -1]
    return out


def stage_for(model: niasa.LuGre | niasa.Elastoplastic, substeps: int = 4) -> niasa.Stage:
    """The default stage with ``model`` as its friction, no noise and no quantisation."""
    return niasa.Stage.als130h(
        noise=False, friction=model, encoder_resolution=0.0, substeps=substeps
    )


def substep_errors(
    model: niasa.LuGre | niasa.Elastoplastic, dz: Callable[[float, float], float]
) -> dict[int, float]:
    """Largest position error [m] of ``niasa.simulate`` against :func:`radau_closed_loop` at 4,
    16 and 64 substeps, over 50 ms of a decaying 2 µm sinusoid (reversals every 25 ms) under the
    factory PID; asserts that the motion does reverse (the pre-sliding part is exercised)."""
    pid = niasa.tunings.factory(stage_for(model))
    fs = 8000.0
    t = np.arange(400) / fs
    reference = 1e-3 + 2e-6 * np.exp(-20 * t) * np.sin(2 * np.pi * 20 * t)
    ref = radau_closed_loop(model, dz, pid, reference, stage_for(model))
    assert np.max(np.abs(np.diff(np.sign(np.diff(ref))))) > 0, "the motion reverses"
    errors = {}
    for substeps in (4, 16, 64):
        tr = niasa.simulate(stage_for(model, substeps), pid, reference, t.size / fs)
        errors[substeps] = float(np.max(np.abs(tr.position - ref)))
    return errors
