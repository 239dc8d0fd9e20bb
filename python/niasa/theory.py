"""The inertia-free settling law of the pre-rolling tail (the paper's design rule for NIASA).

Near the target the stage creeps slowly, so inertia (m ẍ) and the derivative term (kD ė) are
negligible against the stiffnesses and the controller force balances friction, ``u = F_r``.
With ``e = r − x`` and a fixed reference: ``dF_r/dt = −σ′ ė`` (σ′ the local slope dF_r/dx of the
true friction) and, for PID + NIASA (eq. 4), ``du/dt = kP ė + (kI + σ̂′/τ_d) e`` (σ̂′ the
model's slope). Equating, ``(kP + σ′) ė = −(kI + σ̂′/τ_d) e``, so the error decays as
``exp(−t/τ)`` with

    τ = (σ′ + kP) / (kI + σ̂′/τ_d)  =  τ_d (σ′ + kP)/(kP + σ̂′)  when kI = kP/τ_d,

and ``τ = (σ′ + kP)/kI`` for a plain PID (σ̂′ = 0).
"""

from __future__ import annotations

import numpy as np
from numpy.typing import ArrayLike, NDArray

from niasa.controllers import Niasa, Pid
from niasa.stage import Stage
from niasa.trace import Trace

__all__ = ["integrated_decay", "local_slopes", "tail_time_constant"]


def tail_time_constant(
    controller: Pid | Niasa, sigma_slope: ArrayLike, model_slope: ArrayLike = 0.0
) -> NDArray[np.float64]:
    """τ [s] of the inertia-free tail for local slopes ``sigma_slope`` (σ′, true friction)
    and ``model_slope`` (σ̂′, NIASA model) [N/m]; ``model_slope`` is ignored for a PID."""
    pid = controller.pid if isinstance(controller, Niasa) else controller
    s = np.asarray(sigma_slope, dtype=np.float64)
    gain = pid.ki
    if isinstance(controller, Niasa):
        gain = gain + np.asarray(model_slope, dtype=np.float64) / controller.tau_d
    return (s + pid.kp) / gain


def local_slopes(
    trace: Trace, stage: Stage, controller: Pid | Niasa, direction: float
) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """Local slopes σ′, σ̂′ [N/m] at each sample for continued motion in ``direction`` (±1),
    from the recorded true and model friction (the Dahl slope ``σ (1 − s F/fc)^i``)."""
    fr = stage.friction
    if fr is None:
        raise ValueError("the stage has no friction")
    s = float(np.sign(direction))
    sig = fr.slope(trace.friction, s)
    if isinstance(controller, Niasa):
        y = np.clip(1.0 - s * trace.friction_model / controller.fc_hat, 0.0, 2.0)
        hat = controller.sigma_hat * y**controller.shape
    else:
        hat = np.zeros_like(sig)
    return sig, hat


def integrated_decay(
    trace: Trace, stage: Stage, controller: Pid | Niasa, k0: int, k1: int
) -> tuple[float, float]:
    """Measured ``ln(e[k0]/e[k1])`` of a monotone tail and the law's ``∫ dt/τ(t)`` over the
    same samples, τ(t) from the recorded friction (see :func:`local_slopes`)."""
    e = trace.error
    if k1 <= k0 + 10:
        raise ValueError("the tail is too short")
    s = float(np.sign(e[k0]))  # the stage moves towards the target: direction of e
    if not np.all(np.sign(e[k0:k1]) == s):
        raise ValueError("the tail must approach the target from one side")
    sig, hat = local_slopes(trace, stage, controller, s)
    tau = tail_time_constant(controller, sig, hat)
    measured = float(np.log(e[k0] / e[k1]))
    predicted = float(np.sum(stage.period / tau[k0:k1]))
    return measured, predicted
