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

from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike, NDArray

from niasa.control import Controller, Niasa, base_pid
from niasa.friction import Dahl
from niasa.stage import Stage
from niasa.trace import Trace

__all__ = [
    "PREROLLING_SLOPE",
    "TailRegime",
    "integrated_decay",
    "local_slopes",
    "tail_regime",
    "tail_time_constant",
    "tail_window",
]

PREROLLING_SLOPE: float = 0.2
"""A stretch of motion is in pre-rolling when the velocity reverses inside it, or when the true
friction's local slope σ′ for continued motion towards the target stays (median) above this
fraction of σ; below it the contact slides (σ′ → 0 as |F| → fc) and the law does not apply."""


def _dahl(stage: Stage) -> Dahl:
    """The stage's Dahl friction (the law is stated for Dahl's slope)."""
    if not isinstance(stage.friction, Dahl):
        raise ValueError(f"the law needs a Dahl stage, not friction = {stage.friction!r}")
    return stage.friction


def tail_time_constant(
    controller: Controller, sigma_slope: ArrayLike, model_slope: ArrayLike = 0.0
) -> NDArray[np.float64]:
    """τ [s] of the inertia-free tail for local slopes ``sigma_slope`` (σ′, true friction)
    and ``model_slope`` (σ̂′, NIASA model) [N/m]; ``model_slope`` is ignored for a PID."""
    pid = base_pid(controller)
    s = np.asarray(sigma_slope, dtype=np.float64)
    gain: float | NDArray[np.float64] = pid.ki
    if isinstance(controller, Niasa):
        gain = gain + np.asarray(model_slope, dtype=np.float64) / controller.tau_d
    return (s + pid.kp) / gain


def local_slopes(
    trace: Trace, stage: Stage, controller: Controller, direction: float
) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """Local slopes σ′, σ̂′ [N/m] at each sample for continued motion in ``direction`` (±1),
    from the recorded true and model friction (the Dahl slope ``σ (1 − s F/fc)^i``)."""
    fr = _dahl(stage)
    s = float(np.sign(direction))
    sig = fr.slope(trace.friction, s)
    if isinstance(controller, Niasa):
        y = np.clip(1.0 - s * trace.friction_model / controller.fc_hat, 0.0, 2.0)
        hat = controller.sigma_hat * y**controller.shape
    else:
        hat = np.zeros_like(sig)
    return sig, hat


def integrated_decay(
    trace: Trace, stage: Stage, controller: Controller, k0: int, k1: int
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


@dataclass(frozen=True)
class TailRegime:
    """The friction regime of a stretch of a trace (see :func:`tail_regime`)."""

    reversals: int
    """Velocity sign changes inside the stretch."""
    slope_ratio: float
    """Median σ′/σ over the stretch, σ′ for continued motion towards the target."""

    @property
    def prerolling(self) -> bool:
        """Reversals inside the stretch, or a slope well above zero (:data:`PREROLLING_SLOPE`)."""
        return self.reversals > 0 or self.slope_ratio >= PREROLLING_SLOPE


def tail_regime(trace: Trace, stage: Stage, k0: int, k1: int) -> TailRegime:
    """The friction regime of samples ``k0 … k1 - 1`` of ``trace``: velocity reversals and the
    median local slope of the true friction for motion towards the target (the sign of the error
    at ``k0``), relative to σ."""
    fr = _dahl(stage)
    k1 = max(k1, k0 + 1)
    v = trace.velocity[k0:k1]
    signs = np.sign(v[v != 0.0])
    reversals = int(np.count_nonzero(signs[1:] != signs[:-1]))
    towards = float(np.sign(trace.error[k0])) or 1.0
    ratio = float(np.median(fr.slope(trace.friction[k0:k1], towards))) / fr.sigma
    return TailRegime(reversals, ratio)


def tail_window(trace: Trace, high: float, low: float) -> tuple[int, int]:
    """Samples from the last exit of ±``high`` [m] after the move to the first entry into
    ±``low`` [m] after it (the final approach); an empty window (``k0 == k1``) when the record
    ends first."""
    after = trace.t >= trace.move_end
    out = np.flatnonzero(after & (np.abs(trace.error) > high))
    k0 = int(out[-1]) + 1 if out.size else int(np.argmax(after))
    inside = np.flatnonzero(np.abs(trace.error[k0:]) < low)
    return (k0, k0 + int(inside[0])) if inside.size else (k0, k0)
