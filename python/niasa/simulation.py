"""`simulate`: one point-to-point move (or any reference) of a stage under a controller."""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np
from numpy.typing import ArrayLike

from niasa import _checks, _core
from niasa._args import floats, real
from niasa._params import converted, param
from niasa.control import Controller, base_pid
from niasa.errors import ParameterError
from niasa.profiles import DecayingSine, PointToPoint
from niasa.stage import Stage
from niasa.trace import Trace

__all__ = ["Start", "simulate"]

Reference = PointToPoint | DecayingSine | ArrayLike

_SIM_CHANNELS = 18
"""Float buffers of one record length that a simulation allocates (for the size limit's message)."""


@dataclass(frozen=True)
class Start:
    """Initial state of a simulation (SI units).

    Parameters
    ----------
    position : float or None, default None
        Stage position [m]; ``None`` starts on the reference's first value.
    velocity : float, default 0.0
        Stage velocity [m/s].
    friction : float, default 0.0
        True friction force [N], ``|friction| <= fc``.
    friction_model : float, default 0.0
        NIASA model friction F̂ [N], ``|F̂| <= fc_hat``.
    integrator : float, default 0.0
        Controller integral term [N] (also the output held during the initial delay).
    """

    position: float | None = param("m", default=None)
    velocity: float = param("m/s", default=0.0)
    friction: float = param("N", default=0.0)
    friction_model: float = param("N", default=0.0)
    integrator: float = param("N", default=0.0)

    def __post_init__(self) -> None:
        converted(self)


def _sampled_reference(
    reference: Any, n: int, sample_rate: float, lookahead: int
) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray | None, float, np.ndarray]:
    """Position, velocity, acceleration, jerk (a point-to-point move's; ``None`` for other
    references) and move end of ``n`` samples, and the ``lookahead`` samples ``[position,
    velocity, jerk]`` that follow them (read by the interval feedforward)."""
    if isinstance(reference, PointToPoint | DecayingSine):
        t = np.arange(n + lookahead, dtype=np.float64) * (1.0 / sample_rate)  # as the core: k*T
        if isinstance(reference, PointToPoint):
            p, v, a, j = reference.sample_jerk(t)
        else:
            p, v, a = reference.sample(t)
            j = None
        ahead = np.column_stack((p[n:], v[n:], np.zeros(lookahead) if j is None else j[n:]))
        return p[:n], v[:n], a[:n], None if j is None else j[:n], float(reference.duration), ahead
    arr = floats("reference", reference, "m")
    p, v, a, move_end = _core.reference_from_positions(arr, n, float(sample_rate))
    longer = _core.reference_from_positions(arr, n + lookahead, float(sample_rate))
    ahead = np.column_stack((longer[0][n:], longer[1][n:], np.zeros(lookahead)))
    return p, v, a, None, move_end, ahead


def simulate(
    stage: Stage,
    controller: Controller,
    reference: Reference,
    duration: float,
    seed: int = 0,
    *,
    noise: bool = True,
    start: Start | None = None,
    injection: ArrayLike | None = None,
    controller_precision: str = "f64",
) -> Trace:
    """Simulate ``stage`` under ``controller`` following ``reference`` for ``duration`` seconds.

    The interpreter is released while niasa-core runs the loop.

    Parameters
    ----------
    stage : Stage
        The stage (e.g. :meth:`Stage.als130h`).
    controller : controller
        Any controller of the family (:data:`niasa.control.CONTROLLERS`: ``Pid``, ``Niasa``
        and the compensators), at the stage's sample rate.
    reference : PointToPoint, DecayingSine or array_like
        A profile, or positions [m] sampled at the stage's rate (held at the last value).
    duration : float
        Length of the record [s]; ``round(duration * sample_rate)`` samples.
    seed : int, default 0
        Seed of the noise generator (Xoshiro256++); same seed, same result.
    noise : bool, default True
        ``False`` runs without sensor and force noise, whatever the stage's levels.
    start : Start, optional
        Initial state; by default at rest on the reference with no force anywhere.
    injection : array_like, optional
        Test force [N] added to the controller output at each sample (before the computational
        delay and the amplifier), one value per sample of the record; e.g. the sinusoid of a
        loop-transmission measurement. ``Trace.control`` stays the controller's own output.
    controller_precision : {"f64", "f32"}, default "f64"
        The arithmetic of the law in the loop. ``"f64"``: the simulator's own (the reference
        results). ``"f32"``: niasa-control's f32 build fed as a drive feeds it: the reference
        and the reading in whole encoder counts (the error formed in integers), the
        feedforward inputs in f32 (needs an encoder; every law but ``ExternalController``,
        which runs in its own precision).

    Returns
    -------
    Trace

    Raises
    ------
    ParameterError
        Invalid argument (the message names it and its unit).
    DivergenceError
        The simulated state diverged (the message gives the time).
    """
    _checks.stage(stage)
    _checks.controller(controller)
    _checks.model_against_stage(stage, controller)
    duration = real("duration", duration, "s")
    if not (np.isfinite(duration) and duration > 0):
        raise ParameterError(f"invalid duration = {duration} s: must be finite and > 0", "duration")
    seed = _checks.seed(seed)
    # Python's float arrays t, p, v, a, the core's copies and the 11 channels of the trace.
    n = _core.record_samples(float(duration), float(stage.sample_rate), _SIM_CHANNELS)
    if n < 1:
        raise ParameterError(
            f"invalid duration = {duration} s: shorter than one sample period", "duration"
        )
    if not noise:
        stage = stage.without_noise()
    pid = base_pid(controller)
    lookahead = stage.delay_samples + 1 if pid.feedforward_timing == "interval" else 0
    p, v, a, j, move_end, ahead = _sampled_reference(reference, n, stage.sample_rate, lookahead)
    inj = None
    if injection is not None:
        inj = floats("injection", injection, "N")
        if inj.size != n:
            raise ParameterError(
                f"invalid injection: {inj.size} samples for a record of {n} samples", "injection"
            )
    if start is not None and not isinstance(start, Start):
        raise ParameterError(f"invalid start = {start!r}: must be a niasa.Start", "start")
    # The core checks the choice (ParameterError naming controller_precision).
    args = (p, v, a, move_end, seed, start or Start(), inj, ahead, j, str(controller_precision))
    d = _core.simulate(stage, controller, *args)
    return Trace._from_core(d)
