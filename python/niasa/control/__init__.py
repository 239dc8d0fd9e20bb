"""The controller family: the discrete PID (eq. 2), PID + NIASA (eq. 4), and PID loop shaping.

Every controller works in force units (its output is a force command [N]; the amplifier divides
by the force constant) and declares its ``kind``, by which niasa-core dispatches it.
"""

from __future__ import annotations

from niasa.control.niasa import Niasa
from niasa.control.pid import Pid

__all__ = ["Niasa", "Pid"]
