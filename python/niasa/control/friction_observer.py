"""A friction observer with pre-sliding memory (a Maxwell-slip model)."""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any, ClassVar

from niasa._params import instance_of, param
from niasa.control._base import ControlLaw
from niasa.control.pid import Pid, base
from niasa.friction import MaxwellSlip

MAX_ELEMENTS = 32
"""The Maxwell-slip elements niasa-control's struct holds (its arrays' length)."""

__all__ = ["FrictionObserver", "maxwell_slip_fields"]

ELEMENTS = 8
"""The default rule's Maxwell-slip elements [-]."""


@dataclass(frozen=True, repr=False)
class FrictionObserver(ControlLaw):
    """PID + friction observer: ``u = PID + F̂`` [N], F̂ a Maxwell-slip state advanced by
    ``Δx̂ = (x_m[k] − x_m[k−1]) + T · gain · e[k]``.

    The measured increment keeps the model's pre-sliding memory on the stage; the correction
    ``gain · e`` moves the model towards the force the error asks for — the structure of the
    LuGre observer of Canudas de Wit, Olsson, Åström, Lischinsky (IEEE TAC 40(3), 1995) on the
    Maxwell-slip model (Lampaert, Al-Bender, Swevers, IEEE TAC 48(11), 2003). In pre-rolling the
    correction is integral action of gain ``slope · gain`` (NIASA's form with ``gain = 1/τ_d``).
    ``gain = 0`` is :class:`FrictionFeedforward` of the same model on the measured drive, bit
    for bit. The trace's ``friction_model`` channel records F̂.

    Parameters
    ----------
    pid : Pid
        The base PID.
    model : MaxwellSlip
        The observer's pre-sliding model.
    gain : float
        Correction gain [1/s].
    """

    kind: ClassVar[str] = "FrictionObserver"

    pid: Pid = base()
    model: MaxwellSlip = param(convert=instance_of(MaxwellSlip))
    gain: float = param("1/s")

    @classmethod
    def default(
        cls,
        pid: Pid,
        model: Any,
        fraction: float | None = None,
        *,
        fc_fraction: float | None = None,
    ) -> FrictionObserver:
        """The default rule: NIASA's model information and detuning (the Dahl model of
        :meth:`niasa.Niasa.for_stage` on ``model``: σ̂, fĉ), as an 8-element Maxwell-slip model
        with its virgin curve (:meth:`MaxwellSlip.matching`), and NIASA's rate ``gain = 1/τ_d``
        = 100 1/s."""
        from niasa.control.niasa import TAU_D, Niasa

        n = Niasa._from_model(pid, model, fraction, fc_fraction)
        return cls(pid, MaxwellSlip.matching(n.dahl_model, ELEMENTS), 1.0 / TAU_D)

    def _c_abi(
        self, pid: dict[str, float], period: float, delay: int
    ) -> tuple[str, dict[str, Any]] | None:
        elements = maxwell_slip_fields(self.model)
        return "friction_observer", {"pid": pid, "gain_t": self.gain * period, "model": elements}


def maxwell_slip_fields(model: Any) -> dict[str, Any]:
    """niasa-control's ``MaxwellSlipParams`` of ``model`` (a :class:`MaxwellSlip`; ``None``:
    the struct's zeros, a law that does not read it), fields in the struct's order, in f64."""
    k = list(model.stiffness) if model is not None else []
    f = list(model.slip_force) if model is not None else []
    pad = [0.0] * (MAX_ELEMENTS - len(k))
    return {
        "stiffness": k + pad,
        "slip_force": f + pad,
        "w": [fi / ki for ki, fi in zip(k, f, strict=True)] + pad,
        "len": len(k),
    }
