"""Loop transmissions: the analytic loop of the friction-free stage, and swept sine on the
simulated (nonlinear) stage, both as a :class:`LoopTransmission`.

* :mod:`~niasa.frequency.linear` — ``linear_loop`` and the plant, controller and loop responses
  and closed-loop poles of niasa-core's discrete state space;
* :mod:`~niasa.frequency.sweep` — ``loop_transmission``, measured like a servo analyser;
* :mod:`~niasa.frequency.result` — ``LoopTransmission`` (crossovers, resonances, plots);
* :mod:`~niasa.frequency.systems` — the friction-free loop's ``P``, ``C``, ``L``, ``S``, ``T`` as
  python-control discrete systems (``loop_systems``).
"""

from __future__ import annotations

from niasa.crossover import Crossover
from niasa.frequency.linear import (
    closed_loop_poles,
    controller_response,
    crossover_hz,
    linear_loop,
    loop_response,
    plant_response,
)
from niasa.frequency.result import LoopTransmission, Resonance
from niasa.frequency.sweep import loop_transmission
from niasa.frequency.systems import LoopSystems, controller_system, loop_systems, plant_system

__all__ = [
    "Crossover",
    "LoopSystems",
    "LoopTransmission",
    "Resonance",
    "closed_loop_poles",
    "controller_response",
    "controller_system",
    "crossover_hz",
    "linear_loop",
    "loop_response",
    "loop_systems",
    "loop_transmission",
    "plant_response",
    "plant_system",
]
