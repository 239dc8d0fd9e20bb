"""The controller family: the discrete PID (eq. 2), PID + NIASA (eq. 4), the friction
compensators NIASA is compared with (and NPID, its model-free rival, HIGS and impulsive
control), and PID loop shaping.

Every controller works in force units (its output is a force command [N]; the amplifier divides
by the force constant), wraps a base :class:`Pid` (its ``pid``; a :class:`Pid` is its own base)
and declares its ``kind``, by which niasa-core dispatches it; signatures take the
:class:`Controller` protocol. A new law is one file here (a
:class:`~niasa.control._base.ControlLaw` dataclass whose fields declare their units, its base
PID the field :func:`~niasa.control.pid.base`) and one entry in :data:`CONTROLLERS`, plus its
Rust file and arm.
"""

from __future__ import annotations

from niasa.control._base import Controller
from niasa.control.disturbance_observer import DisturbanceObserver
from niasa.control.dither import Dither
from niasa.control.external import ExternalController
from niasa.control.friction_feedforward import FrictionFeedforward
from niasa.control.friction_observer import FrictionObserver
from niasa.control.higs import Higs
from niasa.control.impulsive import ImpulsiveControl
from niasa.control.niasa import Niasa
from niasa.control.npid import Npid
from niasa.control.pid import Pid
from niasa.control.reset_pid import ResetPid
from niasa.control.variable_gain import VariableGainIntegral

__all__ = [
    "CONTROLLERS",
    "Controller",
    "DisturbanceObserver",
    "Dither",
    "ExternalController",
    "FrictionFeedforward",
    "FrictionObserver",
    "Higs",
    "ImpulsiveControl",
    "Niasa",
    "Npid",
    "Pid",
    "ResetPid",
    "VariableGainIntegral",
    "base_pid",
]

CONTROLLERS: tuple[type, ...] = (
    Pid,
    Niasa,
    FrictionFeedforward,
    DisturbanceObserver,
    ResetPid,
    VariableGainIntegral,
    Dither,
    Npid,
    Higs,
    FrictionObserver,
    ImpulsiveControl,
    ExternalController,
)
"""The family's classes: the one registry (``isinstance`` checks and messages derive from it)."""


def base_pid(controller: Controller) -> Pid:
    """The base :class:`Pid` of any controller of the family (its gains and feedforward)."""
    if isinstance(controller, Pid):
        return controller
    pid: Pid = controller.pid  # type: ignore[attr-defined]
    return pid
