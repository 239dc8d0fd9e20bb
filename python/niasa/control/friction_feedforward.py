"""Model-based friction feedforward: the PID's output plus an online friction model's force."""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any, ClassVar, Literal

from niasa._params import instance_of, one_of, param
from niasa.control._base import ControlLaw
from niasa.control.friction_observer import maxwell_slip_fields
from niasa.control.pid import Pid, base
from niasa.friction import (
    KINDS_TEXT,
    MODELS,
    Dahl,
    Elastoplastic,
    FrictionModel,
    GeneralizedMaxwellSlip,
    LuGre,
    MaxwellSlip,
)

__all__ = ["DRIVES", "ON_A_DRIVE", "FrictionFeedforward"]

DRIVES = ("measured", "reference")
"""What may advance the model (its index is the C ABI's ``drive``)."""

ON_A_DRIVE = ("Dahl", "MaxwellSlip", "LuGre", "GeneralizedMaxwellSlip", "Elastoplastic")
"""The models niasa-control's friction feedforward carries, every one of
:data:`niasa.friction.MODELS` (its index is the C ABI's ``model``): each runs with
``controller_precision="f32"`` and exports."""


@dataclass(frozen=True, repr=False)
class FrictionFeedforward(ControlLaw):
    """PID + model-based friction feedforward: ``u = PID + F̂`` [N].

    F̂ is the force of an online copy of ``model`` (any friction model of the family), advanced
    once per sample by its drive: the measured position increments (``"measured"``) or the
    reference increments (``"reference"``). Every model runs niasa-control's law
    (:data:`ON_A_DRIVE`): ``controller_precision="f32"`` and :func:`niasa.export.export`
    take it. A LuGre, GMS or elastoplastic model holds each sample's increment over the sample
    period (its velocity); with ``controller_precision="f32"`` the reference drive sees the
    reference in whole counts, so its micro-damping ``sigma1`` acts on count-quantised
    reference velocities. The classic
    compensation the paper says "relies heavily on model accuracy" (Armstrong-Hélouvry,
    Dupont, Canudas de Wit, Automatica 30, 1994, §5.1). The trace's ``friction_model``
    channel records F̂. A zero-stiffness model (``Dahl(0.0, fc)``) gives F̂ = 0 and the base
    PID bit for bit; the disturbance observer has no such exact limit (it tends to the base
    PID as its bandwidth goes to 0).

    Parameters
    ----------
    pid : Pid
        The base PID (feedforward included).
    model : FrictionModel
        The friction model compensated (any of :data:`niasa.friction.MODELS`).
    drive : {"measured", "reference"}, default "measured"
        What advances the model.
    """

    kind: ClassVar[str] = "FrictionFeedforward"

    pid: Pid = base()
    model: FrictionModel = param(convert=instance_of(MODELS, KINDS_TEXT))
    drive: Literal["measured", "reference"] = param(default="measured", convert=one_of(DRIVES))

    @classmethod
    def default(
        cls,
        pid: Pid,
        model: FrictionModel,
        drive: Literal["measured", "reference"] = "measured",
        fraction: float | None = None,
        *,
        fc_fraction: float | None = None,
    ) -> FrictionFeedforward:
        """The default rule: the same model information and detuning NIASA gets
        (:meth:`niasa.Niasa.for_stage`): a Dahl model of stiffness ``fraction ×
        presliding_stiffness`` and Coulomb level ``fc_fraction × sliding_force`` of ``model``
        (default the paper's 46 % and 94 %), ``model``'s shape.

        Drives: ``"measured"`` (default) compensates the friction the stage feels, but in
        pre-rolling it is positive position feedback of the model's stiffness, which at the full
        nominal stiffness cancels the contact stiffness (niasa 0.2's rule: 7 of 20 steps never
        settled on plants softer than the model); ``"reference"`` never feeds back, and during
        settling (a constant reference) it adds a constant force: the PID's own settling (the
        paper's point). Armstrong-Hélouvry, Dupont, Canudas de Wit, Automatica 30(7), 1994,
        §5.1."""
        from niasa.control.niasa import Niasa

        return cls(pid, Niasa._from_model(pid, model, fraction, fc_fraction).dahl_model, drive)

    def _c_abi(
        self, pid: dict[str, float], period: float, delay: int
    ) -> tuple[str, dict[str, Any]] | None:
        m = self.model
        dahl = {"sigma": 0.0, "fc": 0.0, "shape": 0.0, "rate": 0.0, "unit_shape": False}
        if isinstance(m, Dahl):
            dahl = {
                "sigma": m.sigma,
                "fc": m.fc,
                "shape": m.shape,
                "rate": m.sigma / m.fc,
                "unit_shape": m.shape == 1.0,
            }
        fields: dict[str, Any] = {
            "pid": pid,
            "model": ON_A_DRIVE.index(m.kind),
            "drive": DRIVES.index(self.drive),
            "dahl": dahl,
            "maxwell_slip": maxwell_slip_fields(m if isinstance(m, MaxwellSlip) else None),
            "lugre": _lugre_fields(m if isinstance(m, LuGre) else None, period),
            "gms": _gms_fields(m if isinstance(m, GeneralizedMaxwellSlip) else None, period),
            "elastoplastic": _elastoplastic_fields(
                m if isinstance(m, Elastoplastic) else None, period
            ),
        }
        return "friction_feedforward", fields


def _gms_fields(m: GeneralizedMaxwellSlip | None, period: float) -> dict[str, Any]:
    """niasa-control's ``GmsParams`` of ``m`` on ``period`` [s] (``None``: the struct's
    default, a model that does not read it), in f64, formed as ``GmsParams::new`` forms
    them."""
    if m is None:
        zero = maxwell_slip_fields(None)
        rest = {"sigma2": 0.0, "fs_ratio": 1.0, "period": 0.0, "inv_hvs": 0.0, "rate_h": 0.0}
        return {"elements": zero, "static_elements": zero, **rest, "damping": 0.0}
    static = MaxwellSlip(m.stiffness, tuple(f * m.fs_ratio for f in m.slip_force))
    inv_k = 1.0 / sum(m.stiffness)
    return {
        "elements": maxwell_slip_fields(m),
        "static_elements": maxwell_slip_fields(static),
        "sigma2": m.sigma2,
        "fs_ratio": m.fs_ratio,
        "period": period,
        "inv_hvs": 1.0 / (period * m.vs),
        "rate_h": m.attraction / sum(m.slip_force) * period,
        "damping": m.sigma1 * inv_k / period,
    }


def _lugre_fields(m: LuGre | Elastoplastic | None, period: float) -> dict[str, float]:
    """niasa-control's ``LuGreParams`` of ``m``'s bristles on ``period`` [s] (``None``: zeros)."""
    names = ("sigma0", "sigma1", "sigma2", "fc", "fs", "vs")
    fields = {name: getattr(m, name) if m is not None else 0.0 for name in names}
    return {**fields, "period": period if m is not None else 0.0}


def _elastoplastic_fields(m: Elastoplastic | None, period: float) -> dict[str, Any]:
    """niasa-control's ``ElastoplasticParams`` of ``m`` on ``period`` [s] (``None``: the
    struct's zeros), in f64, formed as ``ElastoplasticParams::new`` forms them (its flat
    transition as ``Transition::new`` at ``g = fc``)."""
    if m is None:
        flat = dict.fromkeys(("z_max", "inv_z_max", "beta", "k", "mid", "curvature"), 0.0)
        lugre = _lugre_fields(None, period)
        return {"lugre": lugre, "z_ba": 0.0, "damping": 0.0, "is_flat": False, "flat": flat}
    inv_z_max = m.sigma0 / m.fc
    beta = m.z_ba * inv_z_max
    k = math.pi / (1.0 - beta)
    flat = {
        "z_max": m.fc / m.sigma0,
        "inv_z_max": inv_z_max,
        "beta": beta,
        "k": k,
        "mid": 0.5 * (1.0 + beta),
        "curvature": 0.5 * k * k + k,
    }
    return {
        "lugre": _lugre_fields(m, period),
        "z_ba": m.z_ba,
        "damping": m.sigma1 / period,
        "is_flat": m.fs == m.fc,
        "flat": flat,
    }
