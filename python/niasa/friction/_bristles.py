"""What the bristle models (:class:`~niasa.LuGre`, :class:`~niasa.Elastoplastic`) share: the
bristle and Stribeck parameters, declared once, and what follows from them alone."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike, NDArray

from niasa import _core
from niasa._args import floats, real
from niasa._params import param
from niasa.errors import ParameterError
from niasa.friction._base import Friction

__all__ = ["Bristles"]


@dataclass(frozen=True, repr=False)
class Bristles(Friction):
    """Base of the bristle models: deflection ``z``, ``F = sigma0 z + sigma1 dz/dt + sigma2 v``,
    the Stribeck curve ``g(v) = fc + (fs - fc) exp(-(v/vs)²)`` (each model documents its
    parameters)."""

    sigma0: float = param("N/m", quantity="stiffness")
    sigma1: float = param("N·s/m")
    sigma2: float = param("N·s/m")
    fc: float = param("N", quantity="force")
    fs: float = param("N", quantity="force")
    vs: float = param("m/s")

    @property
    def force_bound(self) -> float:
        """Largest force the bristles hold at rest [N]: ``fs``."""
        return self.fs

    @property
    def presliding_stiffness(self) -> float:
        """Slope of the virgin curve at rest [N/m]: ``sigma0``."""
        return self.sigma0

    @property
    def sliding_force(self) -> float:
        """Coulomb friction while sliding fast [N]: ``fc``."""
        return self.fc

    def g(self, v: ArrayLike) -> NDArray[np.float64]:
        """Steady sliding friction ``g(v)`` [N] at velocity ``v`` [m/s] (the Stribeck curve)."""
        v = np.asarray(v, dtype=np.float64)
        return self.fc + (self.fs - self.fc) * np.exp(-((v / self.vs) ** 2))

    def force(self, t: ArrayLike, x: ArrayLike, z0: float = 0.0) -> NDArray[np.float64]:
        """Friction force [N] along a sampled motion: positions ``x`` [m] at times ``t`` [s]
        (increasing), from bristle deflection ``z0`` [m] at ``t[0]``, the velocity held over
        each interval (``F[k]`` is the force over the interval ending at ``t[k]``). ``F[0]`` is
        ``sigma0 z0``."""
        tt, xx = floats("t", t, "s"), floats("x", x, "m")
        if tt.size != xx.size:
            raise ParameterError(f"invalid t: {tt.size} times for {xx.size} positions", "t")
        f0 = self.sigma0 * real("z0", z0, "m")
        return _core.friction_force(self, xx, tt, f0)
