"""The Maxwell-slip friction model (Lampaert, Al-Bender, Swevers, IEEE TAC 2003)."""

from __future__ import annotations

from dataclasses import dataclass
from typing import ClassVar

import numpy as np
from numpy.typing import ArrayLike, NDArray

from niasa import _core
from niasa._args import floats, integer, real
from niasa.errors import ParameterError
from niasa.friction._elements import Elements
from niasa.friction.dahl import Dahl

__all__ = ["MaxwellSlip"]

_EMPTY = np.empty(0)


@dataclass(frozen=True, repr=False)
class MaxwellSlip(Elements):
    """Maxwell-slip friction: ``N`` elastic-slip elements in parallel.

    Element ``i`` deflects with the motion until its force ``k_i δ_i`` reaches its slip force
    ``f_i``, then slips; ``F = Σ k_i δ_i``. niasa-core updates it exactly over any
    displacement. Unlike Dahl it has non-local memory: closing an inner hysteresis loop returns
    the force to its value at the loop's start.

    Parameters
    ----------
    stiffness : array_like
        Element stiffnesses [N/m], all > 0 (at most ``niasa._core.MAX_ELEMENTS`` elements).
    slip_force : array_like
        Element slip forces [N], all > 0, one per element.
    """

    kind: ClassVar[str] = "MaxwellSlip"

    @classmethod
    def matching(cls, dahl: Dahl, elements: int = 8) -> MaxwellSlip:
        """A model of ``elements`` elements whose virgin curve matches ``dahl``'s: the same
        initial stiffness (``Σ k_i = sigma``) and the same saturation force (``Σ f_i = fc``).

        The virgin curve is built in force, ``elements`` segments of ``fc/elements`` each, the
        first with Dahl's initial slope and the others with Dahl's slope at their middle
        force. Its largest force error against the Dahl (shape 1) virgin curve is 3.5 % of fc
        for 8 elements and 1.0 % for 32 (niasa-core's tests measure both).
        """
        if not isinstance(dahl, Dahl):
            raise ParameterError(f"invalid dahl = {dahl!r}: must be a niasa.Dahl", "dahl")
        elements = integer("elements", elements, 1, _core.MAX_ELEMENTS)
        k, f = _core.maxwell_slip_matching(dahl.sigma, dahl.fc, dahl.shape, elements)
        return cls(tuple(k), tuple(f))

    @property
    def force_bound(self) -> float:
        """Largest force magnitude [N]: the sum of the slip forces."""
        return float(sum(self.slip_force))

    def scaled(self, stiffness: float, force: float) -> MaxwellSlip:
        """Stiffnesses × ``stiffness``, slip forces × ``force`` [-]."""
        return MaxwellSlip(
            tuple(k * stiffness for k in self.stiffness),
            tuple(f * force for f in self.slip_force),
        )

    def force(self, path: ArrayLike, f0: float = 0.0) -> NDArray[np.float64]:
        """Friction force [N] at each point of a position path [m], from the virgin-curve state
        holding ``f0`` [N] at ``path[0]``."""
        p = floats("path", path, "m")
        return _core.friction_force(self, p, _EMPTY, real("f0", f0, "N"))
