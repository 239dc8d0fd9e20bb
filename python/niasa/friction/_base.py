"""What every friction model shares: the :class:`FrictionModel` protocol the rest of the
package is typed against, and :class:`Friction`, the base of the family's dataclasses
(validation in niasa-core)."""

from __future__ import annotations

from typing import Any, ClassVar, Protocol

from niasa import _core
from niasa._model import Model

__all__ = ["Friction", "FrictionModel", "prerolling_length", "shape_of"]


class FrictionModel(Protocol):
    """Any friction model of the family (:data:`niasa.friction.MODELS`): what a stage, a
    compensator and a campaign need of one."""

    kind: ClassVar[str]

    @property
    def force_bound(self) -> float:
        """Largest force magnitude the model holds at rest [N]."""
        ...

    @property
    def presliding_stiffness(self) -> float:
        """Slope of the virgin curve at rest [N/m]."""
        ...

    @property
    def sliding_force(self) -> float:
        """Friction while sliding [N]."""
        ...

    def scaled(self, stiffness: float, force: float) -> Any:
        """The model with its stiffnesses × ``stiffness`` and its forces × ``force`` [-]."""
        ...

    def to_dict(self) -> dict[str, Any]:
        """The parameters as plain Python values, with a ``kind`` key."""
        ...


def prerolling_length(model: FrictionModel) -> float:
    """The pre-rolling length of ``model`` [m]: ``sliding_force / presliding_stiffness`` (fc/σ
    for a Dahl model), the scale every compensator's default rule sizes its band by."""
    return model.sliding_force / model.presliding_stiffness


def shape_of(model: FrictionModel | None) -> float:
    """The Dahl shape factor of ``model`` [-]: a Dahl model's ``shape``, 1 for any other model
    (or none), the shape a Dahl fit or a Dahl model set from it starts from."""
    return float(getattr(model, "shape", 1.0))


class Friction(Model):
    """Base of the friction dataclasses: niasa-core validates the model once its fields are
    converted."""

    def _check(self) -> None:
        _core.validate_friction(self)
