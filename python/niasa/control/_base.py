"""What every controller shares: the :class:`Controller` protocol the rest of the package is
typed against, and :class:`ControlLaw`, the base of the family's dataclasses (validation in
niasa-core)."""

from __future__ import annotations

import math
from typing import Any, ClassVar, Protocol

from niasa import _core
from niasa._model import Model
from niasa.errors import ParameterError

__all__ = ["ControlLaw", "Controller", "duration_samples", "rounded_samples"]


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

    def _c_abi(
        self, pid: dict[str, float], period: float, delay: int
    ) -> tuple[str, dict[str, Any]] | None:
        """The law's name in niasa-control's C ABI and its coefficient struct (fields in the
        struct's order, in f64: what its ``niasa_<law>_<p>_init`` computes), from the base PID's
        coefficients ``pid``, the period ``period`` [s] and the loop's computational delay
        ``delay`` [samples] (:func:`niasa.export.export`); ``None`` for a law niasa-control does
        not hold (the default)."""
        return None


def rounded_samples(x: float) -> int:
    """Rust's ``f64::round`` of ``x >= 0`` (to nearest, halves away from zero): a duration in
    samples as niasa-control rounds it."""
    f = math.floor(x)
    return f + 1 if x - f >= 0.5 else f


def duration_samples(name: str, seconds: float, period: float, *, up: bool = False) -> int:
    """The duration ``name`` = ``seconds`` [s] in control samples of ``period`` [s], as
    niasa-control counts it (``up``: rounded up; else to nearest, halves away from zero);
    :class:`~niasa.errors.ParameterError` naming it beyond 2^32 − 1 samples (the count's C
    type is ``uint32_t``), with niasa-control's own message."""
    x = seconds / period
    n = math.ceil(x) if up else rounded_samples(x)
    if n > 2**32 - 1:
        raise ParameterError(
            f"invalid {name} = {seconds} s: must be at most 2^32 - 1 samples", name
        )
    return n
