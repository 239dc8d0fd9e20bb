"""A hybrid integrator-gain system (HIGS) in place of the PID's integrator."""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any, ClassVar

from niasa._params import param
from niasa.control._base import ControlLaw
from niasa.control.pid import Pid, base
from niasa.friction import prerolling_length

__all__ = ["Higs"]


@dataclass(frozen=True, repr=False)
class Higs(ControlLaw):
    """PID whose integral term is a hybrid integrator-gain system inside ``±band``.

    Continuous time (Deenen, Heertjes, Heemels, Nijmeijer, ACC 2017; van den Eijnden et al.,
    IEEE Control Systems Letters 4(4), 2020): integrator mode ``İ = ω_h k_h e`` while ``(e, I)``
    stays in the sector ``e I ≥ I²/k_h`` (I between 0 and ``k_h e``), gain mode ``I = k_h e``
    on its boundary. The discrete form used is a projection of the forward step onto the
    sector, which keeps ``0 ≤ e[k] I[k] ≤ k_h e[k]²`` at every sample::

        I⁺   = I[k−1] + T ω_h k_h e[k]
        I[k] = clamp(I⁺, min(0, k_h e[k]), max(0, k_h e[k]))    if |e[k]| < band
        I[k] = I⁺                                               otherwise

    then clamped to the force limit; the rest of the PID is unchanged (the base PID's ``ki`` is
    replaced by ``ω_h k_h``). ``band = 0`` with ``ω_h k_h = ki`` is the base PID bit for bit.
    The sector forces I to zero when the error changes sign, so near the target the HIGS cannot
    hold a friction force larger than ``k_h |e|``.

    Parameters
    ----------
    pid : Pid
        The base PID.
    omega_h : float
        Integrator frequency [rad/s]: the integrator mode's rate is ``omega_h · k_h``.
    k_h : float
        Gain of the gain mode, the sector's slope [N/m].
    band : float
        Error band of the sector [m].
    """

    kind: ClassVar[str] = "Higs"

    pid: Pid = base()
    omega_h: float = param("rad/s")
    k_h: float = param("N/m")
    band: float = param("m", quantity="small_length")

    @classmethod
    def default(cls, pid: Pid, model: Any) -> Higs:
        """The default rule: the integrator mode is the PID's own integrator (``ω_h k_h =
        ki``), the gain mode's gain ``k_h = kp`` (the gain mode at most doubles the
        proportional action), and the sector holds inside ``model``'s pre-rolling length
        ``fc/σ`` (``sliding_force / presliding_stiffness``) [m]. The sources give no rule for
        friction; this one is stated, not tuned."""
        return cls(pid, pid.ki / pid.kp, pid.kp, prerolling_length(model))

    def _c_abi(
        self, pid: dict[str, float], period: float, delay: int
    ) -> tuple[str, dict[str, Any]] | None:
        rate_t = self.omega_h * self.k_h * period
        return "higs", {"pid": pid, "rate_t": rate_t, "k_h": self.k_h, "band": self.band}
