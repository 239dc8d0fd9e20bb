"""NPID: the integral gain raised as the error shrinks inside a band."""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any, ClassVar

from niasa._params import param
from niasa.control._base import ControlLaw
from niasa.control.pid import Pid, base
from niasa.friction import prerolling_length

__all__ = ["Npid"]


@dataclass(frozen=True, repr=False)
class Npid(ControlLaw):
    """Nonlinear PID: integral rate ``kI g(e) e``, ``g(e) = 1 + (gain − 1) max(0, 1 − |e|/band)``.

    The integral gain of the nonlinear PID of Armstrong, Neevel and Kusik (IEEE TCST 9(2), 2001)
    rises as the error shrinks: ``gain × kI`` at zero error, falling linearly to ``kI`` at
    ``|e| = band`` and ``kI`` outside. The schedule is continuous in e (the variable-gain
    integral switches), changes only the integral's rate, never the integral, and needs no
    friction model: NIASA's closest rival (NIASA raises the same gain by the friction model's
    slope instead of the error). ``gain = 1`` or ``band = 0`` is the base PID bit for bit.

    Parameters
    ----------
    pid : Pid
        The base PID.
    band : float
        Error band of the raised gain [m].
    gain : float
        Factor on kI at zero error [-].
    """

    kind: ClassVar[str] = "Npid"

    pid: Pid = base()
    band: float = param("m", quantity="small_length")
    gain: float = param()

    @classmethod
    def default(cls, pid: Pid, model: Any, sigma_hat: float | None = None) -> Npid:
        """The default rule: NIASA's peak gain ``1 + sigma_hat / kp`` at zero error
        (``sigma_hat`` default NIASA's :meth:`~niasa.Niasa.for_stage` stiffness of ``model``),
        tapering to 1 at ``model``'s pre-rolling length ``fc/σ`` [m] — the same model
        information NIASA gets, used only to size the schedule."""
        from niasa.control.niasa import Niasa

        if sigma_hat is None:
            sigma_hat = Niasa._from_model(pid, model).sigma_hat
        return cls(pid, prerolling_length(model), 1.0 + sigma_hat / pid.kp)

    def _c_abi(
        self, pid: dict[str, float], period: float, delay: int
    ) -> tuple[str, dict[str, Any]] | None:
        return "npid", {"pid": pid, "extra_t": pid["ki_t"] * (self.gain - 1.0), "band": self.band}
