"""niasa — ultra-precision point-to-point motion.

Simulates a precision linear stage under digital servo control (moving mass, Dahl pre-rolling
friction, amplifier, encoder quantisation, noise) at the drive's sample rate, with the PID of
eq. 2 and the Nonlinear Integral Action Settling Algorithm (NIASA, eq. 4) of Bucci, Vipperman,
Cole and Ludwick. SI units everywhere; see :mod:`niasa.units` for nm, µm, N/µm.

>>> import niasa
>>> stage = niasa.Stage.als130h()
>>> pid = niasa.tunings.factory(stage)
>>> ctrl = niasa.Niasa(pid, tau_d=0.01, sigma_hat=4e6, fc_hat=0.6)
>>> trace = niasa.simulate(stage, ctrl, niasa.profiles.point_to_point(5e-3, 1.0), 0.6)
"""

from __future__ import annotations

from typing import TYPE_CHECKING

from niasa import compensators, metrics, profiles, tunings, units, variation
from niasa._core import __version__
from niasa._plausible import set_unit_warnings, unit_warnings
from niasa.campaigns import (
    CampaignResult,
    ShootoutResult,
    StepPattern,
    SweepResult,
    TuningResult,
    campaign,
    set_simd,
    shootout,
    simd,
    simd_paths,
    sweep,
    tune,
)
from niasa.control import (
    DisturbanceObserver,
    Dither,
    ExternalController,
    FrictionFeedforward,
    FrictionObserver,
    Higs,
    ImpulsiveControl,
    Niasa,
    Npid,
    Pid,
    ResetPid,
    VariableGainIntegral,
)
from niasa.errors import (
    CheckpointError,
    DivergenceError,
    InternalError,
    ModelWarning,
    NiasaError,
    ParameterError,
    ResultFileError,
    UnitWarning,
)
from niasa.frequency import LoopTransmission, linear_loop, loop_transmission
from niasa.friction import Dahl, Elastoplastic, GeneralizedMaxwellSlip, LuGre, MaxwellSlip
from niasa.mode import Mode
from niasa.simulation import Start, simulate
from niasa.stage import Stage
from niasa.trace import Trace

__all__ = [
    "CampaignResult",
    "CheckpointError",
    "Dahl",
    "DisturbanceObserver",
    "Dither",
    "DivergenceError",
    "Elastoplastic",
    "ExternalController",
    "FrictionFeedforward",
    "FrictionObserver",
    "GeneralizedMaxwellSlip",
    "Higs",
    "ImpulsiveControl",
    "InternalError",
    "LoopTransmission",
    "LuGre",
    "MaxwellSlip",
    "Mode",
    "ModelWarning",
    "Niasa",
    "NiasaError",
    "Npid",
    "ParameterError",
    "Pid",
    "ResetPid",
    "ResultFileError",
    "ShootoutResult",
    "Stage",
    "Start",
    "StepPattern",
    "SweepResult",
    "Trace",
    "TuningResult",
    "UnitWarning",
    "VariableGainIntegral",
    "__version__",
    "campaign",
    "compensators",
    "datasets",
    "identify",
    "io",
    "linear_loop",
    "loop_transmission",
    "metrics",
    "profiles",
    "reproduce",
    "set_simd",
    "set_unit_warnings",
    "shootout",
    "simd",
    "simd_paths",
    "simulate",
    "sweep",
    "tune",
    "tunings",
    "unit_warnings",
    "units",
    "variation",
]


if TYPE_CHECKING:  # the lazy subpackages, typed for checkers (loaded on first use below)
    from niasa import datasets, identify, io, reproduce


def __getattr__(name: str) -> object:
    # The identification, log and reproduction subpackages pull in scipy.optimize and friends;
    # they load on first use so that `import niasa` stays light.
    if name in ("datasets", "identify", "io", "reproduce"):
        import importlib

        return importlib.import_module(f"niasa.{name}")
    raise AttributeError(f"module 'niasa' has no attribute {name!r}")
