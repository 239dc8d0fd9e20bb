"""The LuGre friction model (Canudas de Wit, Olsson, Åström, Lischinsky, IEEE TAC 1995)."""

from __future__ import annotations

from dataclasses import dataclass
from typing import ClassVar

import numpy as np

from niasa.friction._bristles import Bristles

__all__ = ["LuGre"]


@dataclass(frozen=True, repr=False)
class LuGre(Bristles):
    """LuGre friction: ``dz/dt = v - sigma0 |v| z / g(v)``, ``g(v) = fc + (fs - fc)
    exp(-(v/vs)²)``, ``F = sigma0 z + sigma1 dz/dt + sigma2 v``.

    niasa-core integrates z exactly over each plant substep for the substep's held velocity
    (the z-equation is linear in z then, and stiff while sliding: rate ``sigma0 |v| / g(v)``
    ~1e6 1/s), and gives the micro-damping the substep's mean ``dz/dt``, so that its impulse is
    exactly ``sigma1 Δz``; stable and converged for ``sigma1`` up to ``sqrt(sigma0 m)`` and
    through velocity reversals (tests compare it with scipy's Radau on a driven mass in
    closed loop).

    Parameters
    ----------
    sigma0 : float
        Bristle stiffness [N/m] (the pre-rolling stiffness, like Dahl's ``sigma``).
    sigma1 : float
        Micro-damping [N·s/m].
    sigma2 : float
        Viscous friction [N·s/m].
    fc : float
        Coulomb level [N].
    fs : float
        Stiction (breakaway) level [N], ``fs >= fc``.
    vs : float
        Stribeck velocity [m/s].
    """

    kind: ClassVar[str] = "LuGre"

    def scaled(self, stiffness: float, force: float) -> LuGre:
        """``sigma0 × stiffness`` and ``sigma1 × sqrt(stiffness)`` (the bristles' damping ratio
        is kept), ``fc, fs × force`` [-]; ``sigma2`` and ``vs`` kept."""
        return LuGre(
            self.sigma0 * stiffness,
            self.sigma1 * float(np.sqrt(stiffness)),
            self.sigma2,
            self.fc * force,
            self.fs * force,
            self.vs,
        )
