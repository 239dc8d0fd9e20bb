"""A disturbance observer around a PID."""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any, ClassVar

from niasa import _plausible
from niasa._args import reals
from niasa._model import Model
from niasa.control._base import check_base, replaced
from niasa.control.pid import Pid

__all__ = ["DisturbanceObserver"]

BANDWIDTH_FRACTION = 0.2
"""The shoot-out's rule: Q's corner as a fraction of the loop's crossover [-]."""


@dataclass(frozen=True, repr=False)
class DisturbanceObserver(Model):
    """PID + disturbance observer: ``u = PID − d̂`` [N], ``d̂ = Q(z)(m a_meas − u_applied)``.

    ``a_meas`` is the second difference of the measured position (for piecewise-constant forces,
    exactly the mean acceleration over the last two intervals), ``u_applied`` the mean of the
    commands that acted over them (delayed like the plant's: the loop's computational delay),
    and Q two cascaded, strictly proper first-order low-passes of corner ``bandwidth_hz``
    (relative degree 2, so the observer is proper). Ohnishi, Shibata, Murakami, IEEE/ASME
    Trans. Mechatronics 1(1), 1996. The trace's ``friction_model`` channel records d̂.

    Parameters
    ----------
    pid : Pid
        The base PID.
    mass : float
        Nominal moving mass [kg].
    bandwidth_hz : float
        Corner of each of Q's two low-passes [Hz].
    """

    kind: ClassVar[str] = "DisturbanceObserver"
    _units: ClassVar[dict[str, str]] = {"mass": "kg", "bandwidth_hz": "Hz"}

    pid: Pid
    mass: float
    bandwidth_hz: float

    def __post_init__(self) -> None:
        reals(self, {"mass": "kg", "bandwidth_hz": "Hz"})
        check_base(self)
        _plausible.check(self, {"mass": "mass"})

    @classmethod
    def default(cls, pid: Pid, mass: float, crossover_hz: float) -> DisturbanceObserver:
        """The shoot-out's rule: the nominal mass, Q's corners at 0.2 × the crossover [Hz]."""
        return cls(pid, mass, BANDWIDTH_FRACTION * crossover_hz)

    def replace(self, **changes: Any) -> DisturbanceObserver:
        """A copy with some parameters changed."""
        return replaced(self, **changes)
