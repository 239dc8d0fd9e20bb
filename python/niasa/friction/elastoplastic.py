"""The elastoplastic friction model (Dupont, Hayward, Armstrong, Altpeter, IEEE TAC 2002)."""

from __future__ import annotations

from dataclasses import dataclass
from typing import ClassVar

import numpy as np

from niasa._args import real
from niasa._params import param, units
from niasa.errors import ParameterError
from niasa.friction._bristles import Bristles
from niasa.friction.dahl import Dahl

__all__ = ["MATCH_BREAKAWAY", "MATCH_STIFFNESS", "Elastoplastic"]

MATCH_BREAKAWAY = 0.5
"""``z_ba`` of :meth:`Elastoplastic.matching` as a fraction of the sliding deflection
``fc / sigma0`` [-]: half the pre-sliding range is purely elastic."""

MATCH_STIFFNESS = 0.65
"""``sigma0 / sigma`` of :meth:`Elastoplastic.matching` [-]: with the breakaway fraction
:data:`MATCH_BREAKAWAY`, the stiffness factor (on a grid of 0.025) whose virgin curve has the
smallest largest force error against the Dahl (shape 1) virgin curve, 7.0 % of fc
(``tests/test_elastoplastic.py`` measures it). Keeping Dahl's stiffness instead (factor 1)
leaves 21.6 %: the elastic piece rises straight at sigma0 and the sinusoidal transition is
short, so Dahl's curve is matched by a softer spring."""


@dataclass(frozen=True, repr=False)
class Elastoplastic(Bristles):
    """Elastoplastic friction: ``dz/dt = v (1 - α(z, v) z / z_ss(v))``, ``z_ss(v) = sgn(v)
    g(v) / sigma0``, ``g(v) = fc + (fs - fc) exp(-(v/vs)²)``, ``F = sigma0 z + sigma1 dz/dt +
    sigma2 v``.

    ``α`` is the paper's: 0 while the deflection in the direction of motion is at most the
    breakaway deflection ``z_ba`` (and whenever the motion runs against the deflection), 1 at
    ``|z_ss(v)|``, a half sine in between. Below breakaway the model is a spring: small
    oscillations trace closed loops, so a held force does not drift (Dahl and LuGre drift).

    niasa-core integrates z over each plant substep for the substep's held velocity: exactly in
    the elastic and the sliding pieces, implicitly (extrapolated backward Euler, L-stable) over
    the transition; the micro-damping gets the substep's mean ``dz/dt`` as in :class:`LuGre`.
    Tests compare it with scipy's Radau on a driven mass in closed loop.

    Parameters
    ----------
    sigma0 : float
        Bristle stiffness [N/m].
    sigma1 : float
        Micro-damping [N·s/m].
    sigma2 : float
        Viscous friction [N·s/m].
    fc : float
        Coulomb level [N].
    fs : float
        Stiction level [N], ``fs >= fc``.
    vs : float
        Stribeck velocity [m/s].
    z_ba : float
        Breakaway deflection [m], ``0 <= z_ba < fc / sigma0``.
    """

    kind: ClassVar[str] = "Elastoplastic"

    z_ba: float = param("m")

    @classmethod
    def matching(cls, dahl: Dahl, *, sigma1: float = 0.0) -> Elastoplastic:
        """A drift-free model on ``dahl``'s virgin curve: ``sigma0 = MATCH_STIFFNESS × sigma``,
        ``fs = fc`` = Dahl's fc (no stiction, so the sliding level is Dahl's), breakaway at
        ``MATCH_BREAKAWAY`` of the sliding deflection, no viscous term, micro-damping
        ``sigma1`` [N·s/m]. The largest force error against the Dahl virgin curve is 7.0 % of
        fc."""
        if not isinstance(dahl, Dahl):
            raise ParameterError(f"invalid dahl = {dahl!r}: must be a niasa.Dahl", "dahl")
        sigma0 = MATCH_STIFFNESS * dahl.sigma
        return cls(
            sigma0,
            real("sigma1", sigma1, units(cls)["sigma1"]),
            0.0,
            dahl.fc,
            dahl.fc,
            1e-3,
            MATCH_BREAKAWAY * dahl.fc / sigma0,
        )

    def scaled(self, stiffness: float, force: float) -> Elastoplastic:
        """``sigma0 × stiffness``, ``sigma1 × sqrt(stiffness)``, ``fc, fs × force`` and ``z_ba ×
        force / stiffness`` [-] (the breakaway's share of the sliding deflection is kept);
        ``sigma2`` and ``vs`` kept."""
        return Elastoplastic(
            self.sigma0 * stiffness,
            self.sigma1 * float(np.sqrt(stiffness)),
            self.sigma2,
            self.fc * force,
            self.fs * force,
            self.vs,
            self.z_ba * force / stiffness,
        )
