"""A variable-gain integral."""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any, ClassVar

from niasa import _plausible
from niasa._args import reals
from niasa._model import Model
from niasa.control._base import check_base, replaced
from niasa.control.pid import Pid
from niasa.friction import Dahl

__all__ = ["VariableGainIntegral"]


@dataclass(frozen=True, repr=False)
class VariableGainIntegral(Model):
    """PID whose integral gain is ``gain · kI`` while ``|e| < band`` and ``kI`` outside.

    ``I[k] = I[k-1] + T kI g e[k]``, ``g = gain`` inside the band, 1 outside. The switch changes
    only the rate of the integral, never the integral itself, so the output has no bump when it
    switches. ``gain = 1`` or ``band = 0`` is the base PID bit for bit.

    Parameters
    ----------
    pid : Pid
        The base PID.
    band : float
        Error band of the higher gain [m].
    gain : float
        Factor on kI inside the band [-].
    """

    kind: ClassVar[str] = "VariableGainIntegral"
    _units: ClassVar[dict[str, str]] = {"band": "m", "gain": ""}

    pid: Pid
    band: float
    gain: float

    def __post_init__(self) -> None:
        reals(self, {"band": "m", "gain": ""})
        check_base(self)
        _plausible.check(self, {"band": "small_length"})

    @classmethod
    def default(cls, pid: Pid, model: Dahl, sigma_hat: float = 4e6) -> VariableGainIntegral:
        """The shoot-out's rule: the band is the pre-rolling length fc/σ of ``model`` [m], and
        the gain ``1 + sigma_hat / kp``, the integral gain NIASA (σ̂ = 4 N/µm) reaches at the
        start of pre-rolling — the same peak gain, switched by the error instead of the
        friction model."""
        return cls(pid, model.fc / model.sigma, 1.0 + sigma_hat / pid.kp)

    def replace(self, **changes: Any) -> VariableGainIntegral:
        """A copy with some parameters changed."""
        return replaced(self, **changes)
