"""A reset (Clegg-type) integrator."""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any, ClassVar, Literal

from niasa._params import one_of, param
from niasa.control._base import ControlLaw, duration_samples
from niasa.control.pid import Pid, base
from niasa.friction import prerolling_length

__all__ = ["ResetPid"]

MODES = ("once_per_move", "dwell", "every")
C_MODES = {"every": 0, "dwell": 1, "once_per_move": 2}
"""Each mode's value of niasa-control's ``ResetMode`` (its C ABI's ``mode``)."""
"""When a crossing resets the integral."""


@dataclass(frozen=True, repr=False)
class ResetPid(ControlLaw):
    """PID whose integral is reset when the error changes sign while ``|e| < band``.

    A *crossing* at sample k is ``e[k] e[k−1] < 0`` with ``|e[k]| < band``. At a crossing the
    ``mode`` lets fire, ``I[k] = (1 − fraction) I[k−1]``; otherwise the base PID runs
    unchanged. ``fraction = 1`` is Clegg's full reset (Clegg, 1958), ``0 < fraction < 1`` the
    partial reset of PI+CI control (Beker, Hollot, Chait, Han, Automatica 40, 2004). Modes:
    ``"every"`` fires at every crossing (niasa 0.2's law, bit for bit with ``fraction = 1``);
    ``"dwell"`` at a crossing at least ``dwell`` seconds after the last reset;
    ``"once_per_move"`` at the first crossing after each move ends (the first sample at which
    the reference stops changing), then not again until the next move ends. ``band = 0`` is the
    base PID bit for bit.

    Parameters
    ----------
    pid : Pid
        The base PID.
    band : float
        Error band of the reset [m].
    mode : {"once_per_move", "dwell", "every"}, default "once_per_move"
        Which crossings fire.
    dwell : float, default 0.0
        Least time between resets in ``"dwell"`` mode [s].
    fraction : float, default 1.0
        Share of the integral a reset removes [-], in [0, 1].
    """

    kind: ClassVar[str] = "ResetPid"

    pid: Pid = base()
    band: float = param("m", quantity="small_length")
    mode: Literal["once_per_move", "dwell", "every"] = param(
        default="once_per_move", convert=one_of(MODES)
    )
    dwell: float = param("s", default=0.0)
    fraction: float = param(default=1.0)

    @classmethod
    def default(cls, pid: Pid, model: Any) -> ResetPid:
        """The default rule: a full reset once per move, inside the pre-rolling length of
        ``model`` (``sliding_force / presliding_stiffness``, fc/σ for a Dahl model) [m]. One
        reset removes the integral the move wound up; resetting again at every noisy crossing
        throws away the integral that holds the friction, the stage springs back and the cycle
        repeats (niasa 0.2's rule, ``mode="every"``). Clegg (1958); Beker et al. (2004)."""
        return cls(pid, prerolling_length(model), "once_per_move")

    def _c_abi(
        self, pid: dict[str, float], period: float, delay: int
    ) -> tuple[str, dict[str, Any]] | None:
        return "reset_pid", {
            "pid": pid,
            "band": self.band,
            "fraction": self.fraction,
            "dwell": duration_samples("dwell", self.dwell, period, up=True),
            "mode": C_MODES[self.mode],
        }
