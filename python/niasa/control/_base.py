"""What every compensator of the control family shares: a base PID it wraps, validation in
niasa-core, ``replace``."""

from __future__ import annotations

import dataclasses
from typing import Any

from niasa import _core
from niasa.control.pid import Pid
from niasa.errors import ParameterError

__all__ = ["check_base", "replaced"]


def check_base(obj: Any) -> None:
    """Refuses a base that is not a :class:`Pid`, then validates ``obj`` in niasa-core."""
    if not isinstance(obj.pid, Pid):
        raise ParameterError(f"invalid pid = {obj.pid!r}: must be a niasa.Pid", "pid")
    _core.validate_controller(obj)


def replaced(obj: Any, **changes: Any) -> Any:
    """A copy of ``obj`` with some parameters changed."""
    return dataclasses.replace(obj, **changes)
