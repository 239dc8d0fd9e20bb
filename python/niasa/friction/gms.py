"""The generalized Maxwell-slip friction model (Lampaert, Al-Bender, Swevers, IEEE TAC 2003;
Al-Bender, Lampaert, Swevers, IEEE TAC 2005)."""

from __future__ import annotations

from dataclasses import dataclass
from typing import ClassVar

import numpy as np
from numpy.typing import ArrayLike, NDArray

from niasa import _core
from niasa._args import floats, real
from niasa._params import param
from niasa.errors import ParameterError
from niasa.friction._elements import Elements
from niasa.friction.dahl import Dahl
from niasa.friction.maxwell_slip import MaxwellSlip

__all__ = ["GeneralizedMaxwellSlip"]


@dataclass(frozen=True, repr=False)
class GeneralizedMaxwellSlip(Elements):
    """Generalized Maxwell-slip (GMS) friction: Maxwell-slip elements whose slip level follows
    the Stribeck curve, with a rate law while they slide.

    Element ``i`` (stiffness ``k_i``, Coulomb slip force ``f_i``) has the slip level ``s_i(v) =
    f_i (1 + (fs_ratio - 1) exp(-(v/vs)²))``. It sticks (``dF_i/dt = k_i v``) until its force
    reaches ``s_i(v)``, then slips, ``dF_i/dt = sgn(v) C_i (1 - sgn(v) F_i / s_i(v))`` with
    ``C_i = attraction × f_i / Σ f``, until the velocity reverses and every element sticks
    again. ``F = Σ F_i + sigma1 × (stiffness-weighted mean deflection rate) + sigma2 v``
    (``sigma1 v`` while every element sticks). Pre-sliding is Maxwell-slip's: hysteresis with
    return-point memory and no drift; sliding has the Stribeck curve and frictional lag (time
    constant ``s(v) / attraction``). niasa-core updates it exactly for the velocity held over
    each substep; with ``fs_ratio = 1`` and no damping it is :class:`MaxwellSlip`.

    Parameters
    ----------
    stiffness : array_like
        Element stiffnesses [N/m], all > 0 (at most ``niasa._core.MAX_ELEMENTS``).
    slip_force : array_like
        Element Coulomb slip forces [N], all > 0, one per element.
    sigma1 : float
        Micro-damping [N·s/m].
    sigma2 : float
        Viscous friction [N·s/m].
    vs : float
        Stribeck velocity [m/s].
    fs_ratio : float
        Stiction over Coulomb level [-], ``>= 1``.
    attraction : float
        Attraction parameter ``C`` of the sliding rate law [N/s].
    """

    kind: ClassVar[str] = "GeneralizedMaxwellSlip"

    sigma1: float = param("N·s/m")
    sigma2: float = param("N·s/m")
    vs: float = param("m/s")
    fs_ratio: float = param()
    attraction: float = param("N/s")

    @classmethod
    def matching(
        cls,
        dahl: Dahl,
        elements: int = 8,
        *,
        sigma1: float = 0.0,
        sigma2: float = 0.0,
        vs: float = 1e-3,
        fs_ratio: float = 1.0,
        attraction: float | None = None,
    ) -> GeneralizedMaxwellSlip:
        """Elements on ``dahl``'s virgin curve (:meth:`MaxwellSlip.matching`: the same initial
        stiffness and Coulomb saturation, 3.5 % of fc for 8 elements) with the given rate-law
        parameters; ``attraction`` defaults to ``fc / 1 ms`` [N/s] (a 1 ms frictional lag).
        With the defaults (no stiction, no damping) the model is that Maxwell-slip model."""
        ms = MaxwellSlip.matching(dahl, elements)
        c = dahl.fc / 1e-3 if attraction is None else attraction
        return cls(ms.stiffness, ms.slip_force, sigma1, sigma2, vs, fs_ratio, c)

    @property
    def force_bound(self) -> float:
        """Largest force held at rest [N]: ``fs_ratio`` × the sum of the slip forces."""
        return self.fs_ratio * float(sum(self.slip_force))

    def stribeck(self, v: ArrayLike) -> NDArray[np.float64]:
        """Steady sliding friction ``s(v)`` [N] at velocity ``v`` [m/s] (the Stribeck curve)."""
        v = np.asarray(v, dtype=np.float64)
        return float(sum(self.slip_force)) * (
            1.0 + (self.fs_ratio - 1.0) * np.exp(-((v / self.vs) ** 2))
        )

    def scaled(self, stiffness: float, force: float) -> GeneralizedMaxwellSlip:
        """Stiffnesses × ``stiffness``, slip forces and attraction × ``force``, ``sigma1 ×
        sqrt(stiffness)`` [-]; ``sigma2``, ``vs`` and ``fs_ratio`` kept."""
        return GeneralizedMaxwellSlip(
            tuple(k * stiffness for k in self.stiffness),
            tuple(f * force for f in self.slip_force),
            self.sigma1 * float(np.sqrt(stiffness)),
            self.sigma2,
            self.vs,
            self.fs_ratio,
            self.attraction * force,
        )

    def force(self, t: ArrayLike, x: ArrayLike, f0: float = 0.0) -> NDArray[np.float64]:
        """Friction force [N] along a sampled motion: positions ``x`` [m] at times ``t`` [s]
        (increasing), the velocity held over each interval (``F[k]`` is the force over the
        interval ending at ``t[k]``), from the quasi-static virgin-curve state holding ``f0``
        [N] at ``t[0]`` (every element sticking)."""
        tt, xx = floats("t", t, "s"), floats("x", x, "m")
        if tt.size != xx.size:
            raise ParameterError(f"invalid t: {tt.size} times for {xx.size} positions", "t")
        return _core.friction_force(self, xx, tt, real("f0", f0, "N"))
