"""What every controller shares: the :class:`Controller` protocol the rest of the package is
typed against, and :class:`ControlLaw`, the base of the family's dataclasses (validation in
niasa-core)."""

from __future__ import annotations

from typing import Any, ClassVar, Protocol

from niasa import _core
from niasa._model import Model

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
