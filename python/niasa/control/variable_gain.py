"""A variable-gain integral."""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any, ClassVar

from niasa._params import param
from niasa.control._base import ControlLaw
from niasa.control.pid import Pid, base
from niasa.friction import prerolling_length

__all__ = ["VariableGainIntegral"]

PHASE_MARGIN_DEG = 30.0
"""The default rule's least phase margin on the sliding loop [deg]."""


@dataclass(frozen=True, repr=False)
class VariableGainIntegral(ControlLaw):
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

    pid: Pid = base()
    band: float = param("m", quantity="small_length")
    gain: float = param()

    @classmethod
    def default(
        cls,
        pid: Pid,
        model: Any,
        stage: Any,
        phase_margin_deg: float = PHASE_MARGIN_DEG,
        sigma_hat: float | None = None,
    ) -> VariableGainIntegral:
        """The default rule: the band is ``model``'s pre-rolling length ``fc/σ``
        (``sliding_force / presliding_stiffness``) [m]; the gain is the largest that keeps
        ``phase_margin_deg`` (default 30°) on ``stage``'s friction-free (sliding) loop with
        ``gain × ki``, and at most NIASA's peak gain ``1 + sigma_hat / kp`` (``sigma_hat``
        default NIASA's :meth:`~niasa.Niasa.for_stage` stiffness of ``model``). Inside the band
        the stage may still be sliding, so the raised integral must be stable on the sliding
        loop (niasa 0.2's rule, the peak gain alone, left experiment 1's sliding loop with
        −32° of margin). Found by bisection on the discrete loop (the loop
        :func:`niasa.linear_loop` shows)."""
        import numpy as np

        from niasa import _core
        from niasa.control.niasa import Niasa
        from niasa.crossover import bandwidth, crossings

        if sigma_hat is None:
            sigma_hat = Niasa._from_model(pid, model).sigma_hat
        band = prerolling_length(model)
        freqs = np.geomspace(1.0, 0.49 * stage.sample_rate, 600)

        def ok(g: float) -> bool:
            p = pid.replace(ki=g * pid.ki)
            if np.max(np.abs(_core.closed_loop_poles(stage, p))) >= 1.0:
                return False
            c = bandwidth(crossings(freqs, _core.loop_response(stage, p, freqs)))
            return c is not None and bool(c.phase_margin_deg >= phase_margin_deg)

        top = 1.0 + sigma_hat / pid.kp
        if pid.ki == 0.0 or ok(top):
            return cls(pid, band, top)
        lo, hi = 1.0, top
        if not ok(lo):
            return cls(pid, band, 1.0)
        for _ in range(30):
            mid = 0.5 * (lo + hi)
            lo, hi = (mid, hi) if ok(mid) else (lo, mid)
        return cls(pid, band, lo)

    def _c_abi(
        self, pid: dict[str, float], period: float, delay: int
    ) -> tuple[str, dict[str, Any]] | None:
        return "variable_gain", {"pid": pid, "inside_t": pid["ki_t"] * self.gain, "band": self.band}
