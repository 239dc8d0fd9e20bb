"""What the elastic-slip element models (:class:`~niasa.MaxwellSlip`,
:class:`~niasa.GeneralizedMaxwellSlip`) share: the elements, declared once, and what follows
from them alone."""

from __future__ import annotations

from dataclasses import dataclass

from niasa._params import param, real_tuple
from niasa.friction._base import Friction

__all__ = ["Elements"]


@dataclass(frozen=True, repr=False)
class Elements(Friction):
    """Base of the element models: element ``i`` has stiffness ``k_i`` and slip force ``f_i``
    (each model documents its parameters)."""

    stiffness: tuple[float, ...] = param("N/m", quantity="stiffness", convert=real_tuple)
    slip_force: tuple[float, ...] = param("N", quantity="force", convert=real_tuple)

    @property
    def elements(self) -> int:
        """Number of elements."""
        return len(self.stiffness)

    @property
    def presliding_stiffness(self) -> float:
        """Slope of the virgin curve at rest [N/m]: the sum of the stiffnesses."""
        return float(sum(self.stiffness))

    @property
    def sliding_force(self) -> float:
        """Friction while sliding (fast) [N]: the sum of the slip forces."""
        return float(sum(self.slip_force))
