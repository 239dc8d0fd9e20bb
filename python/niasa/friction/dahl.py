"""The Dahl friction model (paper eq. 3), integrated exactly over displacement in niasa-core."""

from __future__ import annotations

from dataclasses import dataclass
from typing import ClassVar

import numpy as np
from numpy.typing import ArrayLike, NDArray

from niasa import _core
from niasa._args import floats, real
from niasa._params import param
from niasa.friction._base import Friction

__all__ = ["Dahl"]

_EMPTY = np.empty(0)


@dataclass(frozen=True, repr=False)
class Dahl(Friction):
    """Dahl friction ``dF/dx = sigma * (1 - F/fc * sgn(dx))**shape``.

    Parameters
    ----------
    sigma : float
        Initial contact (pre-rolling) stiffness [N/m]; the ALS-130H has 8.66e6 (8.66 N/µm).
    fc : float
        Coulomb friction level [N]; the ALS-130H has 0.64.
    shape : float, default 1.0
        Shape factor ``i`` [-]; the paper uses 1. Any ``shape > 0`` is integrated in closed form.
    """

    kind: ClassVar[str] = "Dahl"

    sigma: float = param("N/m", quantity="stiffness")
    fc: float = param("N", quantity="force")
    shape: float = param(default=1.0)

    @property
    def force_bound(self) -> float:
        """Largest force magnitude [N]: ``fc``."""
        return self.fc

    @property
    def presliding_stiffness(self) -> float:
        """Slope of the virgin curve at rest [N/m]: ``sigma``."""
        return self.sigma

    @property
    def sliding_force(self) -> float:
        """Friction while sliding [N]: ``fc``."""
        return self.fc

    def scaled(self, stiffness: float, force: float) -> Dahl:
        """``sigma × stiffness`` and ``fc × force`` [-]; the shape is kept."""
        return Dahl(self.sigma * stiffness, self.fc * force, self.shape)

    def force(self, path: ArrayLike, f0: float = 0.0) -> NDArray[np.float64]:
        """Friction force [N] at each point of a position path [m].

        Parameters
        ----------
        path : array_like
            Positions [m], in the order they are visited.
        f0 : float, default 0.0
            Friction force at ``path[0]`` [N]; ``|f0| <= fc``.
        """
        p = floats("path", path, "m")
        return _core.friction_force(self, p, _EMPTY, real("f0", f0, "N"))

    def slope(self, force: ArrayLike, direction: ArrayLike) -> NDArray[np.float64]:
        """Local slope ``dF/dx`` [N/m] at ``force`` [N] for motion in ``direction`` (its sign;
        one direction for every force, or one each)."""
        f = np.asarray(force, dtype=np.float64)
        d = np.broadcast_to(np.asarray(direction, dtype=np.float64), f.shape)
        out = _core.dahl_slope(
            self.sigma, self.fc, self.shape, np.ascontiguousarray(f.ravel()), d.ravel().copy()
        )
        return out.reshape(f.shape)
