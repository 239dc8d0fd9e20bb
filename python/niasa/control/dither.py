"""Dither after each move."""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any, ClassVar

from niasa._params import param
from niasa.control._base import ControlLaw, duration_samples
from niasa.control.pid import Pid, base
from niasa.friction import prerolling_length

__all__ = ["Dither"]


MOTION_FRACTION = 0.25
"""The default rule: the dither's motion amplitude as a fraction of the pre-rolling length [-]."""

FADE = 0.01
"""The default rule's fade-out [s] (10 periods at 1 kHz)."""


@dataclass(frozen=True, repr=False)
class Dither(ControlLaw):
    """PID + dither: ``u = PID + w(t) · amplitude · sin(2π f (t − t_on))`` [N] while on.

    On at the end of each move (the first sample at which the reference stops changing), off
    once the error has stayed inside ``±off_band`` for ``off_hold`` seconds, until the next move
    ends. From that moment the envelope ``w`` falls linearly from 1 to 0 over ``fade`` seconds
    (``fade = 0``: off at once, niasa 0.2's law bit for bit), so switching off adds no force step
    (the sine itself starts at 0). Dither keeps the contact in micro-motion to break pre-rolling
    stiction (Armstrong-Hélouvry, Dupont, Canudas de Wit, Automatica 30(7), 1994, §5.3).
    ``amplitude = 0`` is the base PID bit for bit.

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
    fade : float, default 0.0
        Duration of the linear fade-out [s].
    """

    kind: ClassVar[str] = "Dither"

    pid: Pid = base()
    amplitude: float = param("N")
    frequency_hz: float = param("Hz")
    off_band: float = param("m", default=10e-9, quantity="small_length")
    off_hold: float = param("s", default=0.01)
    fade: float = param("s", default=0.0)

    @classmethod
    def default(
        cls,
        pid: Pid,
        model: Any,
        mass: float,
        frequency_hz: float = 1000.0,
        fraction: float = MOTION_FRACTION,
    ) -> Dither:
        """The default rule (Armstrong-Hélouvry et al. 1994, §5.3: a dither must move the
        contact, not just add force): the amplitude that moves a free ``mass`` [kg] by
        ``fraction`` (default 0.25) of ``model``'s pre-rolling length ``fc/σ``
        (``sliding_force / presliding_stiffness``) at ``frequency_hz`` (default 1 kHz, above
        both tunings' crossovers and the contact resonance, below Nyquist):
        ``amplitude = fraction (fc/σ) m (2π f)²`` [N]. Off once the error has stayed for 10 ms
        inside the dither's own motion plus 10 nm, then a 10 ms fade-out. niasa 0.2's rule,
        0.1 fc at 1 kHz, moved the mass ≈ 0.9 nm, two orders below fc/σ."""
        from niasa._args import finite_real

        m = finite_real("mass", mass, "kg")
        f = finite_real("frequency_hz", frequency_hz, "Hz")
        length = prerolling_length(model)
        motion = finite_real("fraction", fraction) * length
        amplitude = motion * m * (2 * math.pi * f) ** 2
        return cls(pid, amplitude, f, off_band=10e-9 + motion, off_hold=0.01, fade=FADE)

    def _c_abi(
        self, pid: dict[str, float], period: float, delay: int
    ) -> tuple[str, dict[str, Any]] | None:
        return "dither", {
            "pid": pid,
            "amplitude": self.amplitude,
            "omega_t": 2.0 * math.pi * self.frequency_hz * period,
            "off_band": self.off_band,
            "hold": duration_samples("off_hold", self.off_hold, period, up=True),
            "fade": duration_samples("fade", self.fade, period),
        }
