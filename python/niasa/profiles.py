"""Reference profiles, sampled by niasa-core: point-to-point moves and the identification profile.

Every profile has ``duration`` [s] (the end of the commanded motion) and
``sample(t) -> (position [m], velocity [m/s], acceleration [m/s²])``; after its duration it holds
its final position. :func:`niasa.simulate` also accepts plain position arrays.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np
from numpy.typing import ArrayLike, NDArray

from niasa import _core
from niasa._args import finite_real, real
from niasa._params import converted, param

__all__ = ["DecayingSine", "PointToPoint", "decaying_sine", "point_to_point"]

Sampled = tuple[NDArray[np.float64], NDArray[np.float64], NDArray[np.float64]]


@dataclass(frozen=True)
class PointToPoint:
    """A rest-to-rest move with limited acceleration (and optional velocity, jerk and snap
    limits).

    Triangular velocity when no velocity limit binds, trapezoidal otherwise; a jerk limit turns
    each acceleration step into a ramp (S-curve). A snap limit averages the jerk-limited plan
    over a moving window of ``w = 2 jerk / snap`` [s] (a moving-average FIR filter, Biagiotti &
    Melchiorri, Control Eng. Practice 20(12), 2012): ``p_s(t) = (1/w) ∫_{t−w}^{t} p dτ``, each
    derivative the window's difference of the next lower one, all sampled exactly; the snap is
    then at most ``snap``, velocity, acceleration and jerk stay within their limits, the move
    lasts ``w`` longer. Build it with :func:`point_to_point`.

    Attributes
    ----------
    distance : float
        Signed move distance [m].
    accel : float
        Acceleration limit [m/s²].
    vmax : float or None
        Velocity limit [m/s].
    jerk : float or None
        Jerk limit [m/s³].
    snap : float or None
        Snap limit [m/s⁴] (needs ``jerk``).
    start : float
        Start position [m].
    duration : float
        Duration of the move [s].
    peak_velocity : float
        Peak velocity reached [m/s].
    peak_accel : float
        Peak acceleration reached [m/s²].
    """

    distance: float = param("m")
    accel: float = param("m/s^2")
    vmax: float | None = param("m/s", default=None)
    jerk: float | None = param("m/s^3", default=None)
    start: float = param("m", default=0.0, convert=finite_real)
    snap: float | None = param("m/s^4", default=None)
    duration: float = field(init=False)
    peak_velocity: float = field(init=False)
    peak_accel: float = field(init=False)

    def __post_init__(self) -> None:
        converted(self)
        duration, vpeak, apeak = _core.point_to_point_plan(
            float(self.distance),
            float(self.accel),
            None if self.vmax is None else float(self.vmax),
            None if self.jerk is None else float(self.jerk),
            None if self.snap is None else float(self.snap),
        )
        object.__setattr__(self, "duration", duration)
        object.__setattr__(self, "peak_velocity", vpeak)
        object.__setattr__(self, "peak_accel", apeak)

    @property
    def target(self) -> float:
        """Final position [m]."""
        return self.start + self.distance

    def sample(self, t: ArrayLike) -> Sampled:
        """Position [m], velocity [m/s] and acceleration [m/s²] at times ``t`` [s]."""
        p, v, a, _ = self.sample_jerk(t)
        return p, v, a

    def sample_jerk(
        self, t: ArrayLike
    ) -> tuple[NDArray[np.float64], NDArray[np.float64], NDArray[np.float64], NDArray[np.float64]]:
        """Position [m], velocity [m/s], acceleration [m/s²] and jerk [m/s³] at times ``t`` [s]
        (the jerk is what a snap feedforward, ``Pid(ksff=...)``, reads)."""
        tt = np.ascontiguousarray(t, dtype=np.float64).reshape(-1)
        p, v, a, j = _core.point_to_point_sample(
            float(self.distance), float(self.accel), self.vmax, self.jerk, tt, self.snap
        )
        return p + self.start, v, a, j


def point_to_point(
    distance: float,
    accel: float,
    vmax: float | None = None,
    jerk: float | None = None,
    start: float = 0.0,
    *,
    snap: float | None = None,
) -> PointToPoint:
    """A point-to-point move of ``distance`` [m] at ``accel`` [m/s²].

    Parameters
    ----------
    distance : float
        Signed move distance [m].
    accel : float
        Acceleration and deceleration limit [m/s²].
    vmax : float, optional
        Velocity limit [m/s]; without it the velocity profile is triangular.
    jerk : float, optional
        Jerk limit [m/s³]; without it the acceleration steps.
    start : float, default 0.0
        Start position [m].
    snap : float, optional
        Snap limit [m/s⁴] (needs ``jerk``): the jerk-limited move averaged over a window of
        ``2 jerk / snap`` [s] (see :class:`PointToPoint`); without it the jerk steps.

    Examples
    --------
    The paper's first experiment, 5 mm at 1 m/s² (141 ms, 70.7 mm/s peak):

    >>> move = point_to_point(5e-3, 1.0)
    >>> round(move.duration, 4), round(move.peak_velocity, 4)
    (0.1414, 0.0707)
    """
    return PointToPoint(distance, accel, vmax, jerk, start, snap)


@dataclass(frozen=True)
class DecayingSine:
    """The identification profile of the paper's Fig. 7.

    ``x(t) = start + amplitude * exp(-decay * t) * sin(2π frequency t)`` for ``0 <= t <= duration``,
    then held. Build it with :func:`decaying_sine`.

    Attributes
    ----------
    amplitude : float
        Start amplitude [m] (the paper: 1 µm).
    frequency : float
        Base frequency [Hz] (the paper: 8, 16, 32).
    decay : float
        Exponential decay rate [1/s].
    duration : float
        Length of the profile [s].
    start : float
        Centre position [m].
    """

    amplitude: float = param("m")
    frequency: float = param("Hz")
    decay: float = param("1/s")
    duration: float = param("s")
    start: float = param("m", default=0.0, convert=finite_real)

    def __post_init__(self) -> None:
        converted(self)
        self.sample(np.zeros(1))  # validates through niasa-core

    def sample(self, t: ArrayLike) -> Sampled:
        """Position [m], velocity [m/s] and acceleration [m/s²] at times ``t`` [s]."""
        tt = np.ascontiguousarray(t, dtype=np.float64).reshape(-1)
        p, v, a = _core.decaying_sine_sample(
            float(self.amplitude),
            float(self.frequency),
            float(self.decay),
            float(self.duration),
            tt,
        )
        return p + self.start, v, a


def decaying_sine(
    amplitude: float = 1e-6,
    frequency: float = 8.0,
    decay: float | None = None,
    duration: float = 1.0,
    start: float = 0.0,
) -> DecayingSine:
    """The decaying-sinusoid identification profile (paper Fig. 7).

    Parameters
    ----------
    amplitude : float, default 1e-6
        Start amplitude [m] (the paper's 1 µm).
    frequency : float, default 8.0
        Base frequency [Hz].
    decay : float, optional
        Decay rate [1/s]; by default the amplitude falls to 1 % over ``duration``.
    duration : float, default 1.0
        Length of the profile [s].
    start : float, default 0.0
        Centre position [m].
    """
    if decay is None:
        duration = real("duration", duration, "s")
        decay = np.log(100.0) / duration if duration > 0 else 0.0
    return DecayingSine(amplitude, frequency, decay, duration, start)
