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
