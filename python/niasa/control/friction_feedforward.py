"""Model-based friction feedforward: the PID's output plus an online friction model's force."""

from __future__ import annotations

from dataclasses import dataclass
from typing import ClassVar, Literal

from niasa._params import instance_of, one_of, param
from niasa.control._base import ControlLaw
from niasa.control.pid import Pid, base
from niasa.friction import KINDS_TEXT, MODELS, FrictionModel

__all__ = ["DRIVES", "FrictionFeedforward"]

DRIVES = ("measured", "reference")
"""What may advance the model."""


@dataclass(frozen=True, repr=False)
class FrictionFeedforward(ControlLaw):
    """PID + model-based friction feedforward: ``u = PID + F̂`` [N].

    F̂ is the force of an online copy of ``model`` (any friction model of the family), advanced
    once per sample by its drive: the measured position increments (``"measured"``) or the
    reference increments (``"reference"``). The classic compensation the paper says "relies
    heavily on model accuracy" (Armstrong-Hélouvry, Dupont, Canudas de Wit, Automatica 30,
    1994, §5.1). The trace's ``friction_model`` channel records F̂. A zero-stiffness model
    (``Dahl(0.0, fc)``) gives F̂ = 0 and the base PID bit for bit; the disturbance observer has
    no such exact limit (it tends to the base PID as its bandwidth goes to 0).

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
