"""Linear constraints of a tuning, checked before any campaign is spent on a candidate.

- ``"sliding_margin"``: the phase margin of the sliding (friction-free) loop, from niasa-core's
  discrete loop (:func:`niasa.linear_loop`), at least ``min_phase_margin`` [deg] (30°).
- ``"prerolling"``: the pre-rolling linearisation is stable for every contact stiffness ``k``
  in ``[0, 2σ]`` (σ the nominal friction's presliding stiffness; a Dahl model reversing from
  full sliding starts at slope 2σ and ends at 0): the friction acts as a spring ``-k x`` on the
  measured mass, and a NIASA controller's integral gain is ``ki + ŝ/τ_d`` (paper eq. 4) with the
  model's slope at the same point of its own curve, ``ŝ = k σ̂/σ``. The loop
  is niasa-core's exact ZOH plant (:func:`niasa._core.plant_matrices`) with the spring added
  to its continuous dynamics, closed by the discrete PID of niasa-core's ``linear.rs``
  (backward-rectangular integral, first-order filtered derivative, the stage's delay). At
  ``k = 0`` its poles are niasa-core's ``closed_loop_poles`` (tested).

Laws other than PID and NIASA enter with their base PID (their nonlinear terms are not
linearised; a disturbance observer's own linear dynamics are not in the check either).

The pre-rolling linearisation has no damping but the PID's: near ``k = 2σ`` its contact
resonance (about 500 Hz on the default stage) sits on the edge of the unit circle with the
base PID alone, and any added integral gain pushes it out, while the simulated stage settles
(the Dahl slope falls within nanometres). The check is therefore off by default in
:func:`niasa.tune` (``constraints=("sliding_margin",)``); the report prints what it says.
"""

from __future__ import annotations

import functools
from dataclasses import dataclass
from typing import Any

import numpy as np
from scipy.linalg import expm, logm

from niasa import _core
from niasa.errors import ParameterError

__all__ = ["CONSTRAINTS", "Verdict", "check", "prerolling_poles", "prerolling_radius"]

CONSTRAINTS: tuple[str, ...] = ("sliding_margin", "prerolling")
"""The constraint names :func:`check` knows."""

MIN_PHASE_MARGIN: float = 30.0
"""Least phase margin of the sliding loop [deg]."""

_STIFFNESS_POINTS = 9
"""Contact stiffnesses checked in ``[0, 2σ]`` (evenly spaced, both ends included)."""


@dataclass(frozen=True)
class Verdict:
    """The outcome of :func:`check`: ``ok``, the ``violation`` (0 when ok, > 0 otherwise: the
    margin shortfall [deg] and/or the excess pole radius), and ``why`` (text)."""

    ok: bool
    violation: float
    why: str
    phase_margin: float
    radius: float


def _continuous(stage: Any) -> tuple[np.ndarray, np.ndarray, np.ndarray, int, float]:
    """niasa-core's ZOH plant brought back to continuous time: ``(A_c, b_cmd, b_force, delay,
    T)``, the matrix logarithm of the augmented discrete system (exact for a ZOH); computed
    once per stage (the plant matrices do not depend on the friction)."""
    a_d, b_c, b_f, delay, period = _core.plant_matrices(stage)
    return _logarithm(a_d.tobytes(), a_d.shape[0], b_c.tobytes(), b_f.tobytes(), delay, period)


@functools.lru_cache(maxsize=64)
def _logarithm(
    a_bytes: bytes, n: int, bc_bytes: bytes, bf_bytes: bytes, delay: int, period: float
) -> tuple[np.ndarray, np.ndarray, np.ndarray, int, float]:
    a_d = np.frombuffer(a_bytes).reshape(n, n)
    b_c, b_f = np.frombuffer(bc_bytes), np.frombuffer(bf_bytes)
    n = a_d.shape[0]
    # Scale the states: position [m] and force [N] differ by many orders of magnitude.
    aug = np.eye(n + 2)
    aug[:n, :n] = a_d
    aug[:n, n] = b_c
    aug[:n, n + 1] = b_f
    cont = np.real(logm(aug)) / period
    cont.setflags(write=False)
    return cont[:n, :n], cont[:n, n], cont[:n, n + 1], int(delay), float(period)


def _discrete(a_c: np.ndarray, b: np.ndarray, period: float) -> tuple[np.ndarray, np.ndarray]:
    return _zoh(a_c.tobytes(), a_c.shape[0], b.tobytes(), float(period))


@functools.lru_cache(maxsize=1024)
def _zoh(a_bytes: bytes, n: int, b_bytes: bytes, period: float) -> tuple[np.ndarray, np.ndarray]:
    """Exact ZOH discretisation (cached: a map asks for the same few stiffnesses again)."""
    a_c = np.frombuffer(a_bytes).reshape(n, n)
    b = np.frombuffer(b_bytes)
    aug = np.zeros((n + 1, n + 1))
    aug[:n, :n] = a_c
    aug[:n, n] = b
    e = expm(aug * period)
    return e[:n, :n], e[:n, n]


def prerolling_poles(stage: Any, pid: Any, stiffness: float, ki: float | None = None) -> np.ndarray:
    """Closed-loop poles (z-plane) of ``pid`` (its ``ki`` replaced by ``ki`` [N/(m·s)] when
    given) on ``stage`` with friction linearised as a spring of ``stiffness`` [N/m]."""
    a_c, b_cmd, b_force, d, t = _continuous(stage)
    a_k = a_c.copy()
    a_k[:, 0] -= stiffness * b_force  # friction force -k x on the mass
    a_p, b_p = _discrete(a_k, b_cmd, t)
    np_ = a_p.shape[0]
    kp, kd = float(pid.kp), float(pid.kd)
    ki = float(pid.ki) if ki is None else float(ki)
    cutoff = pid.derivative_cutoff
    alpha = 0.0 if cutoff is None else float(np.exp(-2.0 * np.pi * cutoff * t))
    g = kd * (1.0 - alpha) / t
    ii, iz, iq = np_, np_ + 1, np_ + 2
    n = np_ + 2 + d
    e = np.zeros(n)
    e[0] = -1.0  # e = r - x, r = 0
    i_s = e * (ki * t)
    i_s[ii] += 1.0
    d_s = e * g
    d_s[iz] += 1.0
    z_s = e * (alpha * g - g)
    z_s[iz] += alpha
    u_s = e * kp + i_s + d_s
    if d == 0:
        f_s = u_s
    else:
        f_s = np.zeros(n)
        f_s[iq] = 1.0
    a = np.zeros((n, n))
    a[:np_, :] = np.outer(b_p, f_s)
    a[:np_, :np_] += a_p
    a[ii] = i_s
    a[iz] = z_s
    for j in range(d):
        if j + 1 < d:
            a[iq + j, iq + j + 1] = 1.0
        else:
            a[iq + j] = u_s
    # Balance (positions in m against forces in N) before the eigenvalues.
    from scipy.linalg import matrix_balance

    return np.linalg.eigvals(matrix_balance(a, permute=False)[0])


def _integral_gain(controller: Any, k: float, sigma: float) -> float:
    """The integral gain [N/(m·s)] of ``controller``'s pre-rolling linearisation where the
    plant's slope is ``k`` [N/m] (NIASA: ``ki + (k σ̂/σ)/τ_d``; others: ``ki``)."""
    from niasa.control import Niasa, base_pid

    ki = float(base_pid(controller).ki)
    if isinstance(controller, Niasa) and sigma > 0:
        return ki + k * (controller.sigma_hat / sigma) / controller.tau_d
    return ki


def prerolling_radius(stage: Any, controller: Any) -> float:
    """Largest closed-loop pole radius of the pre-rolling linearisation over contact stiffness
    ``k`` in ``[0, 2σ]`` (NIASA's slope at the same point of its curve); < 1: stable."""
    from niasa.control import base_pid

    model = stage.friction
    sigma = 0.0 if model is None else float(model.presliding_stiffness)
    pid = base_pid(controller)
    worst = 0.0
    for k in np.linspace(0.0, 2.0 * sigma, _STIFFNESS_POINTS if sigma > 0 else 1):
        ki = _integral_gain(controller, float(k), sigma)
        worst = max(worst, float(np.max(np.abs(prerolling_poles(stage, pid, float(k), ki)))))
    return worst


def phase_margin(stage: Any, controller: Any) -> float:
    """Phase margin [deg] of the sliding (friction-free) loop of ``controller``'s base PID."""
    from niasa.control import base_pid

    return _sliding_margin(stage, base_pid(controller))


@functools.lru_cache(maxsize=256)
def _sliding_margin(stage: Any, pid: Any) -> float:
    """:func:`phase_margin` of ``pid`` on ``stage`` (cached: the laws of a tuning share their
    base PID, so a tuning computes it once)."""
    from niasa.frequency import linear_loop

    freqs = np.geomspace(1.0, 0.45 * stage.sample_rate, 600)
    pm = float(linear_loop(stage, pid, freqs).phase_margin_deg)
    return pm if np.isfinite(pm) else -np.inf


def check(
    stage: Any,
    controller: Any,
    constraints: tuple[str, ...] | list[str] = ("sliding_margin",),
    *,
    min_phase_margin: float = MIN_PHASE_MARGIN,
) -> Verdict:
    """Check ``controller`` on ``stage`` against ``constraints`` (names of
    :data:`CONSTRAINTS`), without running any simulation."""
    unknown = [c for c in constraints if c not in CONSTRAINTS]
    if unknown:
        raise ParameterError(
            f"invalid constraints = {list(constraints)}: unknown {unknown}; known: "
            f"{list(CONSTRAINTS)}",
            "constraints",
        )
    violation, why = 0.0, []
    pm = radius = np.nan
    if "sliding_margin" in constraints:
        pm = phase_margin(stage, controller)
        if not pm >= min_phase_margin:
            short = min_phase_margin - pm if np.isfinite(pm) else min_phase_margin
            violation += short
            why.append(f"sliding phase margin {pm:.1f} deg < {min_phase_margin:g} deg")
    if "prerolling" in constraints:
        radius = prerolling_radius(stage, controller)
        if not radius < 1.0:
            violation += 100.0 * (radius - 1.0) + 1e-9
            why.append(f"pre-rolling linearisation unstable (pole radius {radius:.6f})")
    return Verdict(not why, float(violation), "; ".join(why) or "ok", float(pm), float(radius))
