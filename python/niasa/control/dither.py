"""Dither after each move."""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any, ClassVar

from niasa import _plausible
from niasa._args import reals
from niasa._model import Model
from niasa.control._base import check_base, replaced
from niasa.control.pid import Pid
from niasa.friction import Dahl

__all__ = ["Dither"]


@dataclass(frozen=True, repr=False)
class Dither(Model):
    """PID + dither: ``u = PID + amplitude · sin(2π f (t − t_on))`` [N] while on.

    On at the end of each move (the first sample at which the reference stops changing), off
    once the error has stayed inside ``±off_band`` for ``off_hold`` seconds, until the next move
    ends. Dither keeps the contact in micro-motion to break pre-rolling stiction
    (Armstrong-Hélouvry et al., Automatica 30, 1994, §5.3). ``amplitude = 0`` is the base PID
    bit for bit.

    Parameters
    ----------
    pid : Pid
        The base PID.
    amplitude : float
        Dither amplitude [N].
    frequency_hz : float
        Dither frequency [Hz].
    off_band : float, default 10e-9
        In-position band that ends the dither [m].
    off_hold : float, default 0.01
        Time the error must stay in the band [s].
    """

    kind: ClassVar[str] = "Dither"
    _units: ClassVar[dict[str, str]] = {
        "amplitude": "N",
        "frequency_hz": "Hz",
        "off_band": "m",
        "off_hold": "s",
    }

    pid: Pid
    amplitude: float
    frequency_hz: float
    off_band: float = 10e-9
    off_hold: float = 0.01

    def __post_init__(self) -> None:
        reals(self, {"amplitude": "N", "frequency_hz": "Hz", "off_band": "m", "off_hold": "s"})
        check_base(self)
        _plausible.check(self, {"off_band": "small_length"})

    @classmethod
    def default(cls, pid: Pid, model: Dahl) -> Dither:
        """The shoot-out's rule: 0.1 × the nominal fc at 1 kHz (above both tunings'
        crossovers, below Nyquist), off after 10 ms inside ±10 nm."""
        return cls(pid, 0.1 * model.fc, 1000.0)

    def replace(self, **changes: Any) -> Dither:
        """A copy with some parameters changed."""
        return replaced(self, **changes)
