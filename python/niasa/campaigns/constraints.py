"""Linear constraints of a tuning, checked before any campaign is spent on a candidate.

- ``"sliding_margin"``: the phase margin of the sliding (friction-free) loop of the candidate,
  at least ``min_phase_margin`` [deg] (30°): its base PID's from niasa-core's discrete loop
  (:func:`niasa.linear_loop`); a disturbance observer's with its own linear dynamics in the
  loop (:func:`sliding_loop`, the state-space loop below at zero contact stiffness, broken at
  the plant's force input).
- ``"prerolling"``: the pre-rolling linearisation is stable (:func:`prerolling_radius` < 1).

The pre-rolling linearisation
-----------------------------
In pre-rolling the friction acts on the mass as a spring, ``dF = k dx``, and a NIASA
controller's integral gain is ``ki + ŝ/τ_d`` (paper eq. 4) with its model's slope ``ŝ``. The
loop is niasa-core's exact ZOH plant (:func:`niasa._core.plant_matrices`) with the spring added
to its continuous dynamics, closed by the discrete PID of niasa-core's ``linear.rs``
(backward-rectangular integral, first-order filtered derivative, the stage's delay) and, for a
disturbance observer, the observer's own linear dynamics (its acceleration estimate, the
delayed applied force and Q's low-passes, as ``disturbance_observer.rs`` computes them). At
``k = 0`` its poles are niasa-core's ``closed_loop_poles`` (tested).

Which ``k``: a rate-independent model's slope depends on the direction of motion. For Dahl
(shape ``i``), at a friction state ``u = F/fc`` the slope is ``k+ = σ (1 − u)^i`` moving on and
``k− = σ (1 + u)^i`` moving back; right after a reversal from sliding (``|u| = 1``) it is
``2^i σ`` one way and 0 the other. So

- a **non-oscillating** motion (one direction) sees ``k+`` anywhere in ``[0, 2σ]`` (shape 1),
  with NIASA's own slope at the same point of its curve, ``ŝ = k σ̂/σ``: the loop's *real*
  poles must stay inside the unit circle for every such ``k``;
- an **oscillation** of small amplitude ``a`` about any state sees the up-stroke at ``k+`` and
  the down-stroke at ``k−``: its first harmonic (the describing function of the direction-
  dependent slope over a cycle ``x = a sin θ``) has the stiffness ``(k+ + k−)/2``, which for
  shape 1 is exactly ``σ`` at every state; NIASA's switched gain likewise averages to
  ``ki + σ̂/τ_d`` (its switching part, ``∝ sgn(cos θ) sin θ``, has no first harmonic). The 2σ
  slope after a reversal is one-sided and never acts on an oscillation. A finite amplitude
  lowers the stiffness (the secant ``σ tanh(a/ℓ)/(a/ℓ)``, ``ℓ = fc/σ``, towards 0 in sliding)
  and adds the hysteresis loss ``W = 4 fc ℓ (a/ℓ − tanh(a/ℓ))`` per cycle (the area of the
  steady Dahl loop, closed form: a damping, zero to first order at small ``a``). The check
  credits no damping and takes *every* pole for ``k`` in ``[0, σ]`` (shape ``i``: up to
  ``max(1, 2^(i−1)) σ``, the largest ``(k+ + k−)/2``), NIASA's slope ``k σ̂/σ``.

Checked against the simulator (``tests/test_tune.py``): the factory PID reads 0.99971 (its slow
real creep pole) and the paper's setting (σ̂ = 4 N/µm, τ_d = 10 ms) 0.99404, both stable, while
σ̂ = σ with τ_d = 2 ms reads 1.01877 with its unstable pair at 377 Hz, where the simulated stage
hunts at 364 Hz. The two-sided spring at ``k = 2σ`` (the check before) put the factory PID at
0.99997 and the paper's setting at 1.00231 (unstable at about 525 Hz, a frequency the simulated
stage never shows). The check is linear: necessary, not sufficient — the maps find hunting
(quantised, one-sided nonlinearity) at points it passes, e.g. σ̂/σ = 0.1 with τ_d = 2 ms
(0.99421).

Laws other than PID, NIASA and the disturbance observer enter with their base PID (their
nonlinear terms are not linearised).
"""

from __future__ import annotations

import functools
from dataclasses import dataclass
from typing import Any

import numpy as np
from scipy.linalg import expm, logm

from niasa import _core
from niasa.errors import ParameterError

__all__ = [
    "CONSTRAINTS",
    "Verdict",
    "check",
    "phase_margin",
    "prerolling_poles",
    "prerolling_radius",
    "sliding_loop",
]

CONSTRAINTS: tuple[str, ...] = ("sliding_margin", "prerolling")
"""The constraint names :func:`check` knows."""

MIN_PHASE_MARGIN: float = 30.0
"""Least phase margin of the sliding loop [deg]."""

_STIFFNESS_POINTS = 9
"""Contact stiffnesses checked in each range (evenly spaced, both ends included)."""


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
    once per stage whatever its friction (the plant matrices do not depend on it)."""
    return _plant(stage if stage.friction is None else stage.replace(friction=None))


@functools.lru_cache(maxsize=64)
def _plant(stage: Any) -> tuple[np.ndarray, np.ndarray, np.ndarray, int, float]:
    a_d, b_c, b_f, delay, period = _core.plant_matrices(stage)
    n = a_d.shape[0]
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


def prerolling_poles(
    stage: Any, controller: Any, stiffness: float, ki: float | None = None
) -> np.ndarray:
    """Closed-loop poles (z-plane) of ``controller`` on ``stage`` with friction linearised as a
    spring of ``stiffness`` [N/m]: its base PID (integral gain ``ki`` [N/(m·s)] when given,
    else the PID's) and, for a :class:`~niasa.DisturbanceObserver`, the observer's own linear
    dynamics (saturation and quantisation left out)."""
    return _poles([_loop(_continuous(stage), controller, stiffness, ki)])[0]


def _poles(loops: list[np.ndarray]) -> list[np.ndarray]:
    """The eigenvalues of each closed-loop matrix, computed together per size after one
    balancing (positions in m against forces in N) found on the first of that size."""
    from scipy.linalg import matrix_balance

    out: list[np.ndarray] = [np.zeros(0)] * len(loops)
    for n in {a.shape[0] for a in loops}:
        at = [i for i, a in enumerate(loops) if a.shape[0] == n]
        scale = matrix_balance(loops[at[0]], permute=False, separate=True)[1][0]
        stack = np.stack([loops[i] for i in at]) * (scale[None, None, :] / scale[None, :, None])
        for i, ev in zip(at, np.linalg.eigvals(stack), strict=True):
            out[i] = ev
    return out


def _loop(
    plant: tuple[np.ndarray, np.ndarray, np.ndarray, int, float],
    controller: Any,
    stiffness: float,
    ki: float | None,
) -> np.ndarray:
    """The closed-loop matrix of :func:`prerolling_poles` on ``plant`` (:func:`_continuous`)."""
    a_open, b_w, f_s = _open_loop(plant, controller, stiffness, ki)
    return a_open + np.outer(b_w, f_s)


def _open_loop(
    plant: tuple[np.ndarray, np.ndarray, np.ndarray, int, float],
    controller: Any,
    stiffness: float,
    ki: float | None,
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """The loop of :func:`_loop` broken at the plant's force input: ``(A, b, c)`` with the
    state update ``s' = A s + b w`` for a force ``w`` [N] applied to the plant and ``c s`` the
    force the controller would apply [N]; the closed loop is ``w = c s``."""
    from niasa.control import DisturbanceObserver, base_pid

    a_c, b_cmd, b_force, d, t = plant
    a_k = a_c.copy()
    a_k[:, 0] -= stiffness * b_force  # friction force -k x on the mass
    a_p, b_p = _discrete(a_k, b_cmd, t)
    pid = base_pid(controller)
    dob = controller if isinstance(controller, DisturbanceObserver) else None
    np_ = a_p.shape[0]
    kp, kd = float(pid.kp), float(pid.kd)
    ki = float(pid.ki) * (1.0 if dob is None else float(dob.integral)) if ki is None else ki
    cutoff = pid.derivative_cutoff
    alpha = 0.0 if cutoff is None else float(np.exp(-2.0 * np.pi * cutoff * t))
    g = kd * (1.0 - alpha) / t
    # States: the plant's, the PID's integral and derivative filter, the delay line (q_0 the
    # command applied now, computed d samples ago), then the observer's: the two commands
    # before the delay line (u[k-d-1], u[k-d-2]), the two previous measured positions, Q's
    # stages, and (strictly proper Q) the bracket formed last sample.
    ii, iz, iq = np_, np_ + 1, np_ + 2
    order = 0 if dob is None else int(dob.q_order)
    strict = dob is not None and not bool(dob.proper)
    ih = iq + d
    ix = ih + 2
    iy = ix + 2
    n = iq + d + (0 if dob is None else 4 + order + int(strict))
    unit = np.eye(n)
    e = -unit[0]  # e = r - x, r = 0
    i_s = e * (ki * t) + unit[ii]
    d_s = e * g + unit[iz]
    z_s = e * (alpha * g - g) + alpha * unit[iz]
    u_s = e * kp + i_s + d_s
    rows: dict[int, np.ndarray] = {ii: i_s, iz: z_s}
    if dob is not None:
        # The bracket m a_meas - u_applied (disturbance_observer.rs), then Q.
        bracket = (float(dob.mass) / t**2) * (unit[0] - 2.0 * unit[ix] + unit[ix + 1]) - 0.5 * (
            unit[ih] + unit[ih + 1]
        )
        a = float(np.exp(-2.0 * np.pi * float(dob.bandwidth_hz) * t))
        into = unit[iy + order] if strict else bracket
        for k in range(order):
            rows[iy + k] = a * unit[iy + k] + (1.0 - a) * into
            into = unit[iy + k] if strict else rows[iy + k]
        if strict:
            rows[iy + order] = bracket
        u_s = u_s - rows[iy + order - 1]
        rows[ih] = u_s if d == 0 else unit[iq]
        rows[ih + 1] = unit[ih]
        rows[ix] = unit[0]
        rows[ix + 1] = unit[ix]
    f_s = u_s if d == 0 else unit[iq]
    a_open = np.zeros((n, n))
    a_open[:np_, :np_] = a_p
    for j in range(d):
        rows[iq + j] = unit[iq + j + 1] if j + 1 < d else u_s
    for r, row in rows.items():
        a_open[r] = row
    b_w = np.zeros(n)
    b_w[:np_] = b_p
    if ki == 0:  # no integral action: its state is a constant nothing drives (not a pole)
        keep = np.flatnonzero(np.arange(n) != ii)
        return a_open[np.ix_(keep, keep)], b_w[keep], f_s[keep]
    return a_open, b_w, f_s


def prerolling_radius(stage: Any, controller: Any) -> float:
    """Largest closed-loop pole radius of the pre-rolling linearisation (< 1: stable), as the
    module's docstring derives: every pole at an oscillation's stiffness ``k`` in ``[0, σ]``
    (a shape-``i`` Dahl model: ``[0, max(1, 2^(i−1)) σ]``), and the real poles at a one-sided
    stiffness ``k`` in ``[0, 2σ]`` (shape ``i``: ``[0, 2^i σ]``); NIASA's model slope at the
    same point of its curve, ``k σ̂/σ``."""
    from niasa.control import Niasa, base_pid
    from niasa.friction import Dahl

    model = stage.friction
    sigma = 0.0 if model is None else float(model.presliding_stiffness)
    niasa = controller if isinstance(controller, Niasa) else None
    ratio = 0.0 if niasa is None or sigma <= 0 else float(niasa.sigma_hat) / sigma
    shape = float(model.shape) if isinstance(model, Dahl) else 1.0

    # k = j/8 of each range's top (the same floats where the ranges share a point).
    steps = np.arange(_STIFFNESS_POINTS) / (_STIFFNESS_POINTS - 1)
    reads: dict[float, set[str]] = {}
    for k in max(1.0, 2.0 ** (shape - 1.0)) * sigma * steps:
        reads.setdefault(float(k), set()).add("every")  # an oscillation: every pole
    for k in 2.0**shape * sigma * steps:
        reads.setdefault(float(k), set()).add("real")  # one direction: the real ones
    plant = _continuous(stage)
    base = float(base_pid(controller).ki)
    loops = [
        _loop(plant, controller, k, None if niasa is None else base + k * ratio / niasa.tau_d)
        for k in reads
    ]
    worst = 0.0
    for what, p in zip(reads.values(), _poles(loops), strict=True):
        mod = np.abs(p)
        if "every" not in what:
            mod = mod[np.abs(p.imag) <= 1e-9 * np.maximum(mod, 1e-300)]
        if mod.size:
            worst = max(worst, float(np.max(mod)))
    return worst


def phase_margin(stage: Any, controller: Any) -> float:
    """Phase margin [deg] of the sliding (friction-free) loop of ``controller``: its base PID's
    (niasa-core's :func:`~niasa.linear_loop`) and, for a
    :class:`~niasa.DisturbanceObserver`, with the observer's own linear dynamics in the loop
    (:func:`sliding_loop`); ``-inf`` when the loop never crosses 0 dB on the grid."""
    from niasa.control import DisturbanceObserver, base_pid

    if isinstance(controller, DisturbanceObserver):
        return _margin(sliding_loop(stage, controller, _margin_grid(stage)))
    return _sliding_margin(stage, base_pid(controller))


def sliding_loop(stage: Any, controller: Any, freqs: Any) -> Any:
    """The loop transmission (:class:`~niasa.frequency.LoopTransmission`, servo sign: the
    closed loop is ``1/(1 + L)``) of ``controller`` on ``stage``'s friction-free plant, broken
    at the plant's force input, at ``freqs`` [Hz]: the base PID, the delay and, for a
    disturbance observer, its own linear dynamics (the state-space loop of
    :func:`prerolling_poles` at zero contact stiffness; for a PID it equals
    :func:`~niasa.linear_loop`, tested)."""
    from niasa.frequency import LoopTransmission

    f = np.asarray(freqs, dtype=np.float64)
    a, b, c = _open_loop(_continuous(stage), controller, 0.0, None)
    z = np.exp(2j * np.pi * f * stage.period)
    eye = np.eye(a.shape[0])
    g = np.array([c @ np.linalg.solve(zi * eye - a, b) for zi in z])
    ones = np.ones(f.size)
    return LoopTransmission(
        f, -g, ones, 0.0 * ones, None, stage.sample_rate, type(controller).__name__
    )


def _margin_grid(stage: Any) -> np.ndarray:
    """The frequencies [Hz] a phase margin is read on: 600 log-spaced, 1 Hz to 0.45 fs."""
    return np.geomspace(1.0, 0.45 * stage.sample_rate, 600)


def _margin(loop: Any) -> float:
    pm = float(loop.phase_margin_deg)
    return pm if np.isfinite(pm) else -np.inf


@functools.lru_cache(maxsize=256)
def _sliding_margin(stage: Any, pid: Any) -> float:
    """:func:`phase_margin` of ``pid`` on ``stage`` (cached: the laws of a tuning share their
    base PID, so a tuning computes it once)."""
    from niasa.frequency import linear_loop

    return _margin(linear_loop(stage, pid, _margin_grid(stage)))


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
