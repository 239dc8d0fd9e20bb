"""The shoot-out's compensator set, declared once: every compensator at its default rule.

:func:`defaults` is what ``niasa shootout``, the report's section 13, the compensator bench and
the shoot-out example run. Each compensator gets the same information NIASA gets: the stage's
nominal friction model (what identification gives), detuned as NIASA's model is
(:meth:`niasa.Niasa.for_stage`), the nominal mass, and the base PID's crossover on the
friction-free loop; each rule and its source is in its class's ``default``.
"""

from __future__ import annotations

from typing import Any

from niasa.control import (
    DisturbanceObserver,
    Dither,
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
from niasa.errors import ParameterError

__all__ = ["defaults"]


def defaults(
    stage: Any,
    pid: Pid,
    *,
    niasa: Niasa | None = None,
    model: Any = None,
    crossover_hz: float | None = None,
) -> dict[str, Any]:
    """Every compensator at its default rule around base ``pid``, by name.

    ``{"PID", "PID+NIASA", "friction FF", "DOB", "reset", "variable gain", "dither", "NPID",
    "HIGS", "friction observer", "impulsive"}``.

    Parameters
    ----------
    stage : Stage
        The nominal stage: its mass, sample rate and loop; its friction is the model the
        compensators carry unless ``model`` is given.
    pid : Pid
        The base PID every compensator wraps.
    niasa : Niasa, optional
        PID + NIASA; default :meth:`Niasa.for_stage` (on the default stage the paper's
        4 N/µm, 0.6 N). Its ``sigma_hat`` sizes the variable gain's and NPID's peak gain and
        the impulsive pulses.
    model : friction model, optional
        The nominal friction model; default ``stage.friction``.
    crossover_hz : float, optional
        The base PID's crossover [Hz]; default :func:`niasa.frequency.crossover_hz` on ``stage``.
    """
    from niasa.frequency import crossover_hz as base_crossover

    model = stage.friction if model is None else model
    if model is None:
        raise ParameterError(
            "invalid stage: it has no friction to set the compensators' models from", "stage"
        )
    if niasa is None:
        niasa = Niasa._from_model(pid, model)
    if crossover_hz is None:
        crossover_hz = base_crossover(stage, pid)
    return {
        "PID": pid,
        "PID+NIASA": niasa,
        "friction FF": FrictionFeedforward.default(pid, model),
        "DOB": DisturbanceObserver.default(pid, stage.mass, crossover_hz),
        "reset": ResetPid.default(pid, model),
        "variable gain": VariableGainIntegral.default(pid, model, stage, sigma_hat=niasa.sigma_hat),
        "dither": Dither.default(pid, model, stage.mass),
        "NPID": Npid.default(pid, model, sigma_hat=niasa.sigma_hat),
        "HIGS": Higs.default(pid, model),
        "friction observer": FrictionObserver.default(pid, model),
        "impulsive": ImpulsiveControl.default(pid, model, stage.mass, sigma_hat=niasa.sigma_hat),
    }
