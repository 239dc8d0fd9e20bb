"""The friction family: plant friction models, each integrated in niasa-core.

* :class:`Dahl` — the paper's eq. 3, exact over displacement (what NIASA's model assumes);
* :class:`LuGre` — bristles with stiction, Stribeck effect and micro-damping;
* :class:`MaxwellSlip` — elastic-slip elements with non-local memory;
* :class:`Elastoplastic` — LuGre's bristles made elastic below breakaway (no pre-sliding drift);
* :class:`GeneralizedMaxwellSlip` — Maxwell-slip elements with Stribeck slip levels and a
  sliding rate law.

Every model declares its ``kind`` (how niasa-core recognises it), has ``scaled(stiffness,
force)`` (a friction draw as scales of a nominal model), ``force_bound`` [N], and the two
numbers a Dahl-model compensator is set from, ``presliding_stiffness`` [N/m] (the virgin
curve's slope at rest) and ``sliding_force`` [N] (the :class:`FrictionModel` protocol every
signature of the package takes), and goes into ``Stage(friction=...)``. A new model is one file
here (a :class:`~niasa.friction._base.Friction` dataclass whose fields declare their units) and
one entry in :data:`MODELS` (plus its Rust file and arm).
"""

from __future__ import annotations

from niasa.friction._base import FrictionModel, prerolling_length, shape_of
from niasa.friction.dahl import Dahl
from niasa.friction.elastoplastic import Elastoplastic
from niasa.friction.gms import GeneralizedMaxwellSlip
from niasa.friction.lugre import LuGre
from niasa.friction.maxwell_slip import MaxwellSlip

__all__ = [
    "KINDS_TEXT",
    "MODELS",
    "Dahl",
    "Elastoplastic",
    "FrictionModel",
    "GeneralizedMaxwellSlip",
    "LuGre",
    "MaxwellSlip",
    "prerolling_length",
    "shape_of",
]

MODELS: tuple[type, ...] = (Dahl, LuGre, MaxwellSlip, Elastoplastic, GeneralizedMaxwellSlip)
"""The family's classes: the one registry (``isinstance`` checks and messages derive from it)."""

KINDS_TEXT: str = "a friction model (" + ", ".join(f"niasa.{m.__name__}" for m in MODELS) + ")"
"""What an error says a friction argument must be."""
