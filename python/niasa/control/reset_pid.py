"""A reset (Clegg-type) integrator."""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any, ClassVar

from niasa import _plausible
from niasa._args import reals
from niasa._model import Model
from niasa.control._base import check_base, replaced
from niasa.control.pid import Pid
from niasa.friction import Dahl

__all__ = ["ResetPid"]


@dataclass(frozen=True, repr=False)
class ResetPid(Model):
    """PID whose integral is reset to 0 when the error changes sign while ``|e| < band``.

    At sample k, if ``e[k]`` and ``e[k-1]`` have opposite signs and ``|e[k]| < band``, then
    ``I[k] = 0``; otherwise the base PID runs unchanged (Clegg, 1958; Beker et al., Automatica
    40, 2004). ``band = 0`` is the base PID bit for bit.

    Parameters
    ----------
    pid : Pid
        The base PID.
    band : float
        Error band of the reset [m].
    """

    kind: ClassVar[str] = "ResetPid"
    _units: ClassVar[dict[str, str]] = {"band": "m"}

    pid: Pid
    band: float

    def __post_init__(self) -> None:
        reals(self, {"band": "m"})
        check_base(self)
        _plausible.check(self, {"band": "small_length"})

    @classmethod
    def default(cls, pid: Pid, model: Dahl) -> ResetPid:
        """The shoot-out's rule: the band is the nominal model's pre-rolling length fc/σ [m]."""
        return cls(pid, model.fc / model.sigma)

    def replace(self, **changes: Any) -> ResetPid:
        """A copy with some parameters changed."""
        return replaced(self, **changes)
