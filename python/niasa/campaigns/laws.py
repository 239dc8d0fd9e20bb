"""The tunable form of every law of the shoot-out, with equal model information.

:func:`tunable` gives, per law of :func:`niasa.compensators.defaults`, the function that builds
it from its free parameters, their search space and the default rule's values, so that every
law is tuned by :func:`niasa.tune` with the same budget, objective and constraints. Every
model-based law (NIASA, friction feedforward, the friction observer, NPID's peak gain, the
impulsive pulses) gets the same identified model (the stage's nominal friction) and the same
freedom to detune it: the model stiffness ``sigma_ratio = σ̂/σ`` and Coulomb level
``fc_ratio = fĉ/fc`` are tuned parameters of each. The base PID is the same for all and is not
tuned.
"""

from __future__ import annotations

import dataclasses
from collections.abc import Callable
from dataclasses import dataclass
from typing import Any

from niasa.control.niasa import TAU_D, _paper_fractions

__all__ = ["SIGMA_RATIO", "TunableLaw", "tunable"]

SIGMA_RATIO: tuple[float, float, str] = (0.1, 4.0, "log")
"""Search range of a model stiffness over the nominal one, σ̂/σ [-] (issue 24's map range)."""

FC_RATIO: tuple[float, float] = (0.5, 1.5)
"""Search range of a model Coulomb level over the nominal one, fĉ/fc [-]."""

TAU_RANGE: tuple[float, float, str] = (2e-3, 50e-3, "log")
"""Search range of NIASA's (and the observer's) design time constant τ_d [s]."""

BAND_RATIO: tuple[float, float, str] = (0.1, 10.0, "log")
"""Search range of a band over the model's pre-rolling length fc/σ [-]."""


WIDTH_RATIO: tuple[float, float, str] = (0.25, 4.0, "log")
"""Search range of the impulsive pulse width over the default rule's π √(m/σ̂) [-]."""


@dataclass(frozen=True)
class TunableLaw:
    """One law: ``make(**params) -> controller``, the search ``space`` of its parameters
    (``name -> (low, high[, "log"])``) and the ``default`` rule's parameters."""

    name: str
    make: Callable[..., Any]
    space: dict[str, tuple]
    default: dict[str, float]


def tunable(stage: Any, pid: Any, *, crossover_hz: float | None = None) -> dict[str, TunableLaw]:
    """Every law of the shoot-out around base ``pid`` on ``stage``, tunable, by name."""
    from niasa.control import (
        DisturbanceObserver,
        Dither,
        FrictionFeedforward,
        FrictionObserver,
        Higs,
        ImpulsiveControl,
        Niasa,
        Npid,
        ResetPid,
    )
    from niasa.control.disturbance_observer import BANDWIDTH_FRACTION
    from niasa.control.dither import MOTION_FRACTION
    from niasa.frequency import crossover_hz as base_crossover

    model = stage.friction
    if crossover_hz is None:
        crossover_hz = base_crossover(stage, pid)
    frac, fc_frac = _paper_fractions()
    length = model.sliding_force / model.presliding_stiffness

    def niasa(sigma_ratio: float, fc_ratio: float, tau_d: float) -> Any:
        return Niasa._from_model(pid, model, sigma_ratio, fc_ratio, tau_d)

    def feedforward(sigma_ratio: float, fc_ratio: float) -> Any:
        return FrictionFeedforward.default(pid, model, fraction=sigma_ratio, fc_fraction=fc_ratio)

    def observer(sigma_ratio: float, fc_ratio: float, tau_d: float) -> Any:
        obs = FrictionObserver.default(pid, model, sigma_ratio, fc_fraction=fc_ratio)
        return dataclasses.replace(obs, gain=1.0 / tau_d)

    def dob(fraction: float) -> Any:
        return DisturbanceObserver.default(pid, stage.mass, crossover_hz, fraction)

    def reset(band_ratio: float) -> Any:
        return dataclasses.replace(ResetPid.default(pid, model), band=band_ratio * length)

    def npid(band_ratio: float, sigma_ratio: float) -> Any:
        sigma_hat = sigma_ratio * model.presliding_stiffness
        base = Npid.default(pid, model, sigma_hat=sigma_hat)
        return dataclasses.replace(base, band=band_ratio * length)

    def dither(fraction: float) -> Any:
        return Dither.default(pid, model, stage.mass, fraction=fraction)

    def higs(band_ratio: float) -> Any:
        return dataclasses.replace(Higs.default(pid, model), band=band_ratio * length)

    def impulsive(band_ratio: float, sigma_ratio: float, width_ratio: float) -> Any:
        sigma_hat = sigma_ratio * model.presliding_stiffness
        law = ImpulsiveControl.default(pid, model, stage.mass, sigma_hat=sigma_hat)
        width = width_ratio * law.pulse_width
        return dataclasses.replace(law, band=band_ratio * length, pulse_width=width)

    paper = {"sigma_ratio": frac, "fc_ratio": fc_frac}
    laws = [
        TunableLaw("PID", lambda: pid, {}, {}),
        TunableLaw(
            "PID+NIASA",
            niasa,
            {"sigma_ratio": SIGMA_RATIO, "fc_ratio": FC_RATIO, "tau_d": TAU_RANGE},
            {**paper, "tau_d": TAU_D},
        ),
        TunableLaw(
            "friction FF", feedforward, {"sigma_ratio": SIGMA_RATIO, "fc_ratio": FC_RATIO}, paper
        ),
        TunableLaw("DOB", dob, {"fraction": (0.05, 2.0, "log")}, {"fraction": BANDWIDTH_FRACTION}),
        TunableLaw("reset", reset, {"band_ratio": BAND_RATIO}, {"band_ratio": 1.0}),
        TunableLaw(
            "dither", dither, {"fraction": (0.02, 1.0, "log")}, {"fraction": MOTION_FRACTION}
        ),
        TunableLaw(
            "NPID",
            npid,
            {"band_ratio": BAND_RATIO, "sigma_ratio": SIGMA_RATIO},
            {"band_ratio": 1.0, "sigma_ratio": frac},
        ),
        TunableLaw("HIGS", higs, {"band_ratio": BAND_RATIO}, {"band_ratio": 1.0}),
        TunableLaw(
            "friction observer",
            observer,
            {"sigma_ratio": SIGMA_RATIO, "fc_ratio": FC_RATIO, "tau_d": TAU_RANGE},
            {**paper, "tau_d": TAU_D},
        ),
        TunableLaw(
            "impulsive",
            impulsive,
            {"band_ratio": BAND_RATIO, "sigma_ratio": SIGMA_RATIO, "width_ratio": WIDTH_RATIO},
            {"band_ratio": 1.0, "sigma_ratio": frac, "width_ratio": 1.0},
        ),
    ]
    return {law.name: law for law in laws}
