"""The analytic loop of the friction-free stage: niasa-core's discrete state space, evaluated.

``L(e^{jωT}) = C(z) P(z)`` with the rigid-body plant under a zero-order hold (mass, viscous
term, current loop if any), the computational delay and the PID with its derivative filter,
evaluated exactly at ``z = e^{j2πf/f_s}`` (no continuous approximation). The loop is built once,
in niasa-core's ``linear.rs``; these functions check their arguments and call it.
"""

from __future__ import annotations

import numpy as np
from numpy.typing import ArrayLike, NDArray

from niasa import _checks, _core
from niasa.control import Controller
from niasa.frequency.result import LoopTransmission
from niasa.stage import Stage

__all__ = [
    "closed_loop_poles",
    "controller_response",
    "crossover_hz",
    "linear_loop",
    "loop_response",
    "plant_response",
]


def _grid(freqs: NDArray[np.float64]) -> NDArray[np.float64]:
    """``freqs`` [Hz] as a contiguous float array (the core checks the range)."""
    return np.ascontiguousarray(np.atleast_1d(np.asarray(freqs, dtype=np.float64)).ravel())


def plant_response(stage: Stage, freqs: ArrayLike) -> NDArray[np.complex128]:
    """Discrete plant ``P`` from force command [N] to measured position [m] at ``freqs`` [Hz]
    (each in (0, Nyquist)), computational delay included."""
    f = np.asarray(freqs, dtype=np.float64)
    return _core.plant_response(_checks.stage(stage), _grid(f)).reshape(f.shape)


def controller_response(
    stage: Stage, controller: Controller, freqs: ArrayLike
) -> NDArray[np.complex128]:
    """Discrete PID ``C`` [N/m] at ``freqs`` [Hz] (a NIASA controller's base PID)."""
    f = np.asarray(freqs, dtype=np.float64)
    ctrl = _checks.controller(controller)
    return _core.controller_response(_checks.stage(stage), ctrl, _grid(f)).reshape(f.shape)


def loop_response(stage: Stage, controller: Controller, freqs: ArrayLike) -> NDArray[np.complex128]:
    """Discrete loop transmission ``L = C P`` [-] of the friction-free loop at ``freqs`` [Hz]."""
    f = np.asarray(freqs, dtype=np.float64)
    ctrl = _checks.controller(controller)
    return _core.loop_response(_checks.stage(stage), ctrl, _grid(f)).reshape(f.shape)


def closed_loop_poles(stage: Stage, controller: Controller) -> NDArray[np.complex128]:
    """Poles (z-plane) of the discrete friction-free closed loop ``1 / (1 + C P)``.

    The eigenvalues of the closed loop's state matrix (ZOH plant, ``d`` samples of delay, the
    filtered-derivative PID in a minimal realisation; a NIASA controller's base PID): as many as
    the roots of ``den_C den_P z^d + num_C num_P``. Inside the unit circle: stable.
    """
    return _core.closed_loop_poles(_checks.stage(stage), _checks.controller(controller))


def crossover_hz(stage: Stage, controller: Controller) -> float:
    """The crossover [Hz] of ``controller``'s base PID on ``stage``'s discrete friction-free
    loop (:func:`linear_loop` on 400 log-spaced points from 1 Hz to 3 kHz): what the default
    rules of the compensators, the shaped reference and the tunable laws are sized from."""
    return float(linear_loop(stage, controller, np.geomspace(1.0, 3000.0, 400)).crossover_hz)


def linear_loop(stage: Stage, controller: Controller, freqs: ArrayLike) -> LoopTransmission:
    """The analytic discrete loop transmission of the friction-free stage.

    ``L(e^{jωT}) = C(z) P(z)`` with the rigid-body plant under a zero-order hold (mass, viscous
    term, current loop if any), the computational delay and the PID with its derivative filter,
    evaluated exactly at ``z = e^{j2πf/f_s}`` (no continuous approximation). Friction and noise
    are ignored; for a :class:`~niasa.Niasa` controller this is its base PID's loop (the NIASA
    term is a nonlinear function of the friction state).

    Parameters
    ----------
    stage : Stage
        The stage; its mass, sample rate, delay, viscous term and current loop are used.
    controller : Pid or Niasa
        The controller.
    freqs : array_like
        Frequencies [Hz], strictly increasing, in (0, Nyquist).

    Returns
    -------
    LoopTransmission
        With ``coherence`` 1, ``distortion`` 0 and ``drive`` None.

    Raises
    ------
    ParameterError
        ``freqs`` empty, not increasing, or outside (0, Nyquist); ``controller`` of wrong type.
    """
    _checks.stage(stage)
    ctrl = _checks.controller(controller)
    f = _checks.frequencies(stage, freqs)
    big_l = _core.loop_response(stage, ctrl, f)
    return LoopTransmission(
        f, big_l, np.ones_like(f), np.zeros_like(f), None, stage.sample_rate, "linear"
    )
