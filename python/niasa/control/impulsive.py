"""Impulsive control: fixed-width force pulses inside an error band after each move."""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any, ClassVar

from niasa._params import param
from niasa.control._base import ControlLaw, duration_samples
from niasa.control.pid import Pid, base
from niasa.errors import ParameterError
from niasa.friction import prerolling_length

__all__ = ["ImpulsiveControl"]

REST_WIDTHS = 4.0
"""The default rule's rest between pulses, in pulse widths [-] (two pre-rolling periods)."""


@dataclass(frozen=True, repr=False)
class ImpulsiveControl(ControlLaw):
    """PID + fixed-width force pulses for the last nanometres: ``u[k] = PID[k] + p[k]`` [N].

    After the pulse-width control of Yang and Tomizuka (ASME J. Dyn. Sys., Meas., Control
    110(3), 1988), which fires force pulses inside an error band; here the width is fixed and
    the height follows the error. Discrete form, period T, ``n = round(pulse_width / T) ≥ 1``
    and ``n_rest = round(rest / T)`` samples::

        a pulse fires at sample k_f when the law is armed, no pulse or rest is running,
        |e[k_f]| < band and stiffness · e[k_f] ≠ 0;
        p[k] = stiffness · e[k_f]  [N]   for k_f ≤ k < k_f + n,   0 otherwise;
        the next pulse may fire at k_f + n + n_rest at the earliest.

    The law arms at the sample a move ends (``r[k] == r[k−1] != r[k−2]``) and disarms, cutting
    a running pulse, at the first sample the reference changes, so no pulse fires during a
    move. The base PID runs unchanged throughout. ``band = 0`` or ``stiffness = 0`` is the
    base PID bit for bit.

    Parameters
    ----------
    pid : Pid
        The base PID.
    band : float
        Error band inside which pulses fire [m].
    pulse_width : float
        Width of each pulse [s] (whole control samples, at least one).
    stiffness : float
        Pulse height per metre of the error at the firing sample [N/m].
    rest : float, default 0.0
        Time after a pulse ends before the next may fire [s].
    """

    kind: ClassVar[str] = "ImpulsiveControl"

    pid: Pid = base()
    band: float = param("m", quantity="small_length")
    pulse_width: float = param("s")
    stiffness: float = param("N/m")
    rest: float = param("s", default=0.0)

    @classmethod
    def default(
        cls, pid: Pid, model: Any, mass: float, sigma_hat: float | None = None
    ) -> ImpulsiveControl:
        """The default rule, sized to the pre-rolling contact (stated, not tuned: the source
        sizes pulses to stiction, which pre-rolling friction does not have): on a mass ``m``
        [kg] held by a contact spring ``σ̂`` [N/m] (default NIASA's
        :meth:`~niasa.Niasa.for_stage` stiffness of ``model``: the same model information
        NIASA gets), a force step ``H`` from rest carries the mass to ``2H/σ̂`` with zero
        velocity after half the contact period ``π √(m/σ̂)``. So ``pulse_width = π √(m/σ̂)``
        [s] and ``stiffness = σ̂/2`` [N/m]: a pulse would carry the free contact through the
        error and stop it there. Pulses fire inside ``model``'s pre-rolling length ``fc/σ``
        [m], with ``rest = 4 pulse_width`` (two contact periods) between them."""
        from niasa._args import finite_real
        from niasa.control.niasa import Niasa

        m = finite_real("mass", mass, "kg")
        if sigma_hat is None:
            sigma_hat = Niasa._from_model(pid, model).sigma_hat
        s = finite_real("sigma_hat", sigma_hat, "N/m")
        width = math.pi * math.sqrt(m / s) if m > 0 and s > 0 else 0.0
        return cls(pid, prerolling_length(model), width, s / 2.0, REST_WIDTHS * width)

    def _c_abi(
        self, pid: dict[str, float], period: float, delay: int
    ) -> tuple[str, dict[str, Any]] | None:
        width = duration_samples("pulse_width", self.pulse_width, period)
        if width < 1:
            raise ParameterError(
                f"invalid pulse_width = {self.pulse_width} s: must last at least one control "
                f"sample (>= half the control period, {period} s)",
                "pulse_width",
            )
        return "impulsive", {
            "pid": pid,
            "band": self.band,
            "stiffness": self.stiffness,
            "width": width,
            "rest": duration_samples("rest", self.rest, period),
        }
