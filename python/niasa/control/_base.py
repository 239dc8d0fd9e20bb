"""What every controller shares: the :class:`Controller` protocol the rest of the package is
typed against, and :class:`ControlLaw`, the base of the family's dataclasses (validation in
niasa-core)."""

from __future__ import annotations

from typing import TYPE_CHECKING, Any, ClassVar, Literal, Protocol

from niasa import _core
from niasa._model import Model

if TYPE_CHECKING:
    from niasa.stage import Stage

__all__ = ["ControlLaw", "Controller"]


class Controller(Protocol):
    """Any controller of the family (:data:`niasa.control.CONTROLLERS`): it declares its
    ``kind`` and exports its parameters; its base PID is :func:`niasa.control.base_pid`."""

    kind: ClassVar[str]

    def to_dict(self) -> dict[str, Any]:
        """The parameters as plain Python values, with a ``kind`` key."""
        ...


class ControlLaw(Model):
    """Base of the controller dataclasses: niasa-core validates the law once its fields are
    converted (a compensator's base PID is a ``pid`` field declared by
    :func:`niasa.control.pid.base`)."""

    def _check(self) -> None:
        _core.validate_controller(self)

    def export(self, stage: Stage, precision: Literal["f64", "f32"] = "f64") -> dict[str, Any]:
        """The law's per-sample coefficients for the drive library niasa-control on ``stage``
        (period [s], force limit [N], encoder resolution [m/count]), in SI and per count,
        JSON-able; ``precision`` is the drive's float type. See :func:`niasa.export.export`
        (and :func:`niasa.export.c_header` for a C initialiser)."""
        from niasa.export import export

        return export(self, stage, precision=precision)
