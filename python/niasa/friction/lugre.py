"""The LuGre friction model (Canudas de Wit, Olsson, Åström, Lischinsky, IEEE TAC 1995)."""

from __future__ import annotations

from dataclasses import dataclass
from typing import ClassVar

import numpy as np
from numpy.typing import ArrayLike, NDArray

from niasa import _core
from niasa._args import floats, real
from niasa._params import param
from niasa.errors import ParameterError
from niasa.friction._base import Friction

__all__ = ["LuGre"]


@dataclass(frozen=True, repr=False)
class LuGre(Friction):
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

    def force(self, t: ArrayLike, x: ArrayLike, z0: float = 0.0) -> NDArray[np.float64]:
        """Friction force [N] along a sampled motion: positions ``x`` [m] at times ``t`` [s]
        (increasing), from bristle deflection ``z0`` [m] at ``t[0]``, the velocity held over
        each interval. ``F[0]`` is ``sigma0 z0``."""
        tt, xx = floats("t", t, "s"), floats("x", x, "m")
        if tt.size != xx.size:
            raise ParameterError(f"invalid t: {tt.size} times for {xx.size} positions", "t")
        f0 = self.sigma0 * real("z0", z0, "m")
        return _core.friction_force(self, xx, tt, f0)
