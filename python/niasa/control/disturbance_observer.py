"""A disturbance observer around a PID."""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any, ClassVar, Literal

from niasa._args import integer, real
from niasa._params import param
from niasa.control._base import ControlLaw
from niasa.control.pid import Pid, base
from niasa.errors import ParameterError

__all__ = ["DisturbanceObserver"]

BANDWIDTH_FRACTION = 0.5
"""The default rule: Q's corner as a fraction of the loop's crossover [-] (0.5–1 × crossover,
Kempf & Kobayashi, IEEE TCST 7(5), 1999)."""

MAX_Q_ORDER = 4
"""Most first-order stages Q may have (niasa-core's ``MAX_Q_ORDER``)."""


_NAMED = {"drop": 0.0, "keep": 1.0}
"""The named factors on the base PID's integral gain."""


def _integral(name: str, value: Any, unit: str) -> float:
    """A factor on ki [-], or ``"drop"`` (0) / ``"keep"`` (1)."""
    if isinstance(value, str):
        if value not in _NAMED:
            raise ParameterError(
                f"invalid {name} = {value!r}: 'drop', 'keep' or a factor on ki", name
            )
        return _NAMED[value]
    return real(name, value, unit)


def _q_order(name: str, value: Any, unit: str) -> int:
    """An integer from 1 to :data:`MAX_Q_ORDER`."""
    return integer(name, value, 1, MAX_Q_ORDER, unit)


def _flag(name: str, value: Any, unit: str) -> bool:
    """A bool."""
    if not isinstance(value, bool):
        raise ParameterError(f"invalid {name} = {value!r}: must be a bool", name)
    return value


@dataclass(frozen=True, repr=False)
class DisturbanceObserver(ControlLaw):
    """PID + disturbance observer: ``u = PID − d̂`` [N], ``d̂ = Q(z)(m a_meas − u_applied)``.

    ``a_meas`` is the second difference of the measured position (for piecewise-constant forces,
    exactly the mean acceleration over the last two intervals), ``u_applied`` the mean of the
    commands that acted over them (delayed like the plant's: the loop's computational delay),
    and Q ``q_order`` cascaded first-order low-passes of corner ``bandwidth_hz``,
    ``a = exp(−2π f T)``: proper, ``y[k] = a y[k−1] + (1−a) x[k]`` (the bracket of sample k is
    known at k), or strictly proper, ``y[k] = a y[k−1] + (1−a) x[k−1]`` (one sample of lag per
    stage; niasa 0.2's form). Ohnishi, Shibata, Murakami, IEEE/ASME Trans. Mechatronics 1(1),
    1996; Umeno & Hori, IEEE Trans. Ind. Electron. 38(5), 1991. The trace's
    ``friction_model`` channel records d̂.

    ``Q/(1−Q)`` has a pole at z = 1: the observer is an integral action of its own, so the
    base PID's integral is dropped by default (a PD + DOB, as Kempf & Kobayashi design it);
    keeping it gives a double integrator that hunts. ``integral="keep", proper=False`` is
    niasa 0.2's observer bit for bit.

    Parameters
    ----------
    pid : Pid
        The base PID.
    mass : float
        Nominal moving mass [kg].
    bandwidth_hz : float
        Corner of each of Q's low-passes [Hz].
    integral : {"drop", "keep"} or float, default "drop"
        Factor on the base PID's integral gain [-]: ``"drop"`` is 0, ``"keep"`` 1; stored as
        the float.
    q_order : int, default 2
        Number of Q's first-order stages, 1 to 4.
    proper : bool, default True
        Proper stages (``True``) or strictly proper ones (niasa 0.2).
    """

    kind: ClassVar[str] = "DisturbanceObserver"

    pid: Pid = base()
    mass: float = param("kg", quantity="mass")
    bandwidth_hz: float = param("Hz")
    integral: float | Literal["drop", "keep"] = param(default="drop", convert=_integral)
    q_order: int = param(default=2, convert=_q_order)
    proper: bool = param(default=True, convert=_flag)

    @classmethod
    def default(
        cls, pid: Pid, mass: float, crossover_hz: float, fraction: float = BANDWIDTH_FRACTION
    ) -> DisturbanceObserver:
        """The default rule: a PD + DOB — the base PID's integral dropped, Q two proper stages
        at ``fraction`` × the crossover (default 0.5; Kempf & Kobayashi, IEEE TCST 7(5), 1999,
        put Q at 0.5–1 × the loop's bandwidth), the nominal ``mass`` [kg]; ``crossover_hz``
        [Hz] is the base PID's on the friction-free loop. niasa 0.2's rule was 0.2 × the
        crossover with the integral kept and strictly proper stages."""
        return cls(pid, mass, fraction * crossover_hz, "drop", 2, True)

    def _c_abi(
        self, pid: dict[str, float], period: float, delay: int
    ) -> tuple[str, dict[str, Any]] | None:
        return "disturbance_observer", {
            "pid": pid,
            "a": math.exp(-2.0 * math.pi * self.bandwidth_hz * period),
            "m_t2": self.mass / (period * period),
            "ki_t": pid["ki_t"] * float(self.integral),
            "delay": delay,
            "order": self.q_order,
            "proper": self.proper,
        }
