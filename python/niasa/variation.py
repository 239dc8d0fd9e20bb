"""How the true friction varies from one step (or run) to the next.

A friction specification turns a random generator into per-step scales of the stage's own model
(``scales``: stiffness and force level relative to the nominal, which any friction model applies
with its ``scaled``), or into per-step Dahl parameters (``draw``). Everything is relative to the
stage's own friction unless a specification says otherwise by name:

* :class:`FixedFriction` — the same parameters for every step (default: the stage's own);
* :class:`FrictionDistribution` — the default: stiffness and force-level scales re-drawn per step
  from truncated normals around 1, with the *relative* spread of the paper's Table 2
  (identification-profile method): sigma × 1 ± 0.212 within [0.400, 1.786], fc × 1 ± 0.281 within
  [0.609, 3.328] — on the default stage that is 8.66 ± 1.84 N/µm within [3.46, 15.47] N/µm and
  0.64 ± 0.18 N within [0.39, 2.13] N, on your stage the same spread around your parameters;
* :class:`DahlDistribution` — absolute Dahl parameters per step (``sigma`` [N/m], ``fc`` [N]);
  :meth:`FrictionDistribution.paper` is Table 2 itself, the ALS-130H's numbers on any stage;
* :class:`FrictionMap` — parameters as a function of position along the travel (interpolated at
  the step's target);
* :class:`FrictionSequence` — given parameters, one set per step (replaying the friction of a
  measured stage or the draws of another campaign).

Draws use a :class:`numpy.random.Generator`, so the same seed gives the same parameters.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any

import numpy as np
from numpy.typing import ArrayLike, NDArray

from niasa import _core
from niasa.errors import ParameterError
from niasa.friction import Dahl, FrictionModel

__all__ = [
    "DahlDistribution",
    "FixedFriction",
    "FrictionDistribution",
    "FrictionMap",
    "FrictionSequence",
    "FrictionSpec",
    "TruncatedNormal",
]


@dataclass(frozen=True)
class TruncatedNormal:
    """A truncated normal distribution on ``[low, high]`` whose own mean and standard deviation
    are ``mean`` and ``std`` (same unit) — the sample statistics a table such as the paper's
    Table 2 reports. The underlying normal's ``loc`` and ``scale`` are solved for (they differ
    from ``mean``, ``std`` when a bound is within a few standard deviations) by niasa-core's
    deterministic Newton fit, which raises :class:`~niasa.ParameterError` naming the argument
    for non-finite values, ``std < 0``, bounds that do not contain ``mean`` (``low``), ``mean``
    on a bound when ``std > 0``, and a ``std`` no truncated normal on the bounds has."""

    mean: float
    std: float
    low: float
    high: float
    loc: float = field(init=False, repr=False)
    scale: float = field(init=False, repr=False)

    def __post_init__(self) -> None:
        for name in ("mean", "std", "low", "high"):
            object.__setattr__(self, name, float(getattr(self, name)))
        loc, scale = _core.truncated_normal_fit(self.mean, self.std, self.low, self.high)
        object.__setattr__(self, "loc", loc)
        object.__setattr__(self, "scale", scale)

    def sample(self, rng: np.random.Generator, n: int) -> NDArray[np.float64]:
        """``n`` draws by inversion: ``n`` uniforms from ``rng`` (``Generator.random``) mapped
        through the normal's inverse CDF restricted to ``[low, high]`` (on the side of the
        normal where the bound's tail is not tiny, so that no precision is lost), clipped to
        the bounds; ``std = 0`` draws no uniforms and gives ``mean``. The draws depend only on
        numpy's uniform stream and niasa-core's normal CDF and quantile (``truncated_normal.rs``:
        IEEE arithmetic and pure-Rust functions, the same bits on every CPU), not on
        ``scipy.stats``' sampler or the platform's maths library."""
        if self.std == 0:
            return np.full(n, self.mean)
        return _core.truncated_normal_sample(
            self.loc, self.scale, self.low, self.high, rng.random(n)
        )


@dataclass(frozen=True)
class FixedFriction:
    """The same friction for every step; ``None`` keeps the stage's own."""

    dahl: Dahl | None = None

    def draw(
        self, rng: np.random.Generator, targets: ArrayLike, default: FrictionModel | None
    ) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
        """Per-step ``(sigma [N/m], fc [N])`` for steps ending at ``targets`` [m]."""
        n = np.size(targets)
        d = self.dahl or default
        if d is None:
            raise ParameterError("the stage has no friction to keep fixed", "friction")
        d = _nominal(d)
        return np.full(n, d.sigma), np.full(n, d.fc)

    def scales(
        self, rng: np.random.Generator, targets: ArrayLike
    ) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
        """Per-step ``(stiffness, force)`` scales [-]: 1 (the stage's own model every step)."""
        if self.dahl is not None:
            raise ParameterError(
                "invalid friction: FixedFriction(dahl) fixes Dahl parameters; on a stage of "
                "another friction model use FixedFriction() (the stage's own model)",
                "friction",
            )
        n = np.size(targets)
        return np.ones(n), np.ones(n)


_TABLE2_SPREAD = {"sigma": (1.84e6, 3.46e6, 15.47e6), "fc": (0.18, 0.39, 2.13)}
"""Table 2 (identification-profile method): standard deviation, minimum and maximum of sigma
[N/m] and fc [N]. Their means are the default stage's Dahl parameters (niasa-core's
``stage.rs``), read from there so that the calibration is written down once."""


def _table2(name: str) -> tuple[float, float, float, float]:
    """Table 2's ``(mean, std, min, max)`` of ``name`` ("sigma" [N/m] or "fc" [N])."""
    mean = _core.als130h()["friction"][name]
    return (mean, *_TABLE2_SPREAD[name])


def _paper_sigma() -> TruncatedNormal:
    return TruncatedNormal(*_table2("sigma"))


def _paper_fc() -> TruncatedNormal:
    return TruncatedNormal(*_table2("fc"))


def _relative(name: str) -> TruncatedNormal:
    """Table 2's spread of ``name`` relative to its mean (a scale distribution of mean 1)."""
    mean, std, low, high = _table2(name)
    return TruncatedNormal(1.0, std / mean, low / mean, high / mean)


def _nominal(default: FrictionModel | None) -> Dahl:
    if not isinstance(default, Dahl):
        raise ParameterError(
            "invalid friction: a relative FrictionDistribution draws Dahl parameters around the "
            "stage's own Dahl model and the stage has none; pass FrictionDistribution.paper() or "
            "a DahlDistribution for absolute parameters",
            "friction",
        )
    return default


@dataclass(frozen=True)
class FrictionDistribution:
    """Friction re-drawn per step relative to the stage's own model: stiffness and force-level
    scales [-] from truncated normals around 1.

    The default is the *relative* spread of the paper's Table 2 (identification-profile
    method), applied around your stage's parameters: a stage of 20 N/µm gets 20 × (1 ± 0.212)
    N/µm. For every friction model the scales go through its ``scaled`` (Dahl: sigma, fc;
    LuGre: sigma0, sigma1 ∝ √, fc, fs; Maxwell-slip: every element). The shape factor stays the
    stage's. For the ALS-130H's absolute numbers on any stage use :meth:`paper`.

    Parameters
    ----------
    stiffness : TruncatedNormal
        Scale of the contact stiffness [-] (default mean 1, std 0.212, within [0.400, 1.786]).
    force : TruncatedNormal
        Scale of the friction force level [-] (default mean 1, std 0.281, within
        [0.609, 3.328]).
    """

    stiffness: TruncatedNormal = field(default_factory=lambda: _relative("sigma"))
    force: TruncatedNormal = field(default_factory=lambda: _relative("fc"))

    def __post_init__(self) -> None:
        for name in ("stiffness", "force"):
            tn = getattr(self, name)
            if not isinstance(tn, TruncatedNormal) or not tn.low > 0:
                raise ParameterError(
                    f"invalid {name} = {tn!r}: a TruncatedNormal of scales with low > 0", name
                )

    @staticmethod
    def paper() -> DahlDistribution:
        """Table 2's absolute numbers (sigma 8.66 ± 1.84 N/µm within [3.46, 15.47] N/µm, fc
        0.64 ± 0.18 N within [0.39, 2.13] N), the ALS-130H's, whatever the stage."""
        return DahlDistribution()

    def scales(
        self, rng: np.random.Generator, targets: ArrayLike
    ) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
        """Per-step ``(stiffness, force)`` scales [-]: all stiffness scales are drawn first,
        then all force scales."""
        n = np.size(targets)
        return self.stiffness.sample(rng, n), self.force.sample(rng, n)

    def draw(
        self, rng: np.random.Generator, targets: ArrayLike, default: FrictionModel | None = None
    ) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
        """Per-step ``(sigma [N/m], fc [N])``: the scales times ``default``'s (the stage's
        Dahl model; required)."""
        nominal = _nominal(default)
        ks, kf = self.scales(rng, targets)
        return ks * nominal.sigma, kf * nominal.fc


@dataclass(frozen=True)
class DahlDistribution:
    """Absolute Dahl parameters re-drawn per step from truncated normals (``sigma`` [N/m],
    ``fc`` [N]), the same on any stage; the default is the paper's Table 2
    (:meth:`FrictionDistribution.paper`). On a stage of another friction model the draws act
    as scales relative to their means. The shape factor stays the stage's.
    """

    sigma: TruncatedNormal = field(default_factory=_paper_sigma)
    fc: TruncatedNormal = field(default_factory=_paper_fc)

    def __post_init__(self) -> None:
        if self.sigma.low < 0:
            raise ParameterError(f"invalid sigma.low = {self.sigma.low} N/m: must be >= 0", "sigma")
        if self.fc.low <= 0:
            raise ParameterError(f"invalid fc.low = {self.fc.low} N: must be > 0", "fc")

    def draw(
        self, rng: np.random.Generator, targets: ArrayLike, default: FrictionModel | None = None
    ) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
        """Per-step ``(sigma [N/m], fc [N])``: all sigmas are drawn first, then all fcs."""
        n = np.size(targets)
        return self.sigma.sample(rng, n), self.fc.sample(rng, n)

    def scales(
        self, rng: np.random.Generator, targets: ArrayLike
    ) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
        """Per-step ``(stiffness, force)`` scales [-]: the draws relative to the means (the
        same random numbers as :meth:`draw`)."""
        sigma, fc = self.draw(rng, targets)
        return sigma / self.sigma.mean, fc / self.fc.mean


@dataclass(frozen=True)
class FrictionMap:
    """Friction along the travel: ``sigma`` [N/m] and ``fc`` [N] given at ``positions`` [m],
    linearly interpolated at each step's target (held constant beyond the ends)."""

    positions: tuple[float, ...]
    sigma: tuple[float, ...]
    fc: tuple[float, ...]

    def __post_init__(self) -> None:
        arrays = {
            k: np.asarray(getattr(self, k), dtype=np.float64) for k in ("positions", "sigma", "fc")
        }
        n = arrays["positions"].size
        for k, a in arrays.items():
            if a.ndim != 1 or a.size != n or n == 0 or not np.all(np.isfinite(a)):
                raise ParameterError(
                    f"invalid {k}: need {max(n, 1)} finite values like positions", k
                )
            object.__setattr__(self, k, tuple(a.tolist()))
        if np.any(np.diff(arrays["positions"]) <= 0):
            raise ParameterError("invalid positions: must be strictly increasing [m]", "positions")
        if np.any(arrays["sigma"] < 0):
            raise ParameterError("invalid sigma: must be >= 0 N/m", "sigma")
        if np.any(arrays["fc"] <= 0):
            raise ParameterError("invalid fc: must be > 0 N", "fc")

    def draw(
        self, rng: np.random.Generator, targets: ArrayLike, default: FrictionModel | None = None
    ) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
        """Per-step ``(sigma [N/m], fc [N])`` at ``targets`` [m] (no randomness)."""
        x = np.asarray(targets, dtype=np.float64).reshape(-1)
        return np.interp(x, self.positions, self.sigma), np.interp(x, self.positions, self.fc)

    def scales(
        self, rng: np.random.Generator, targets: ArrayLike
    ) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
        """Per-step ``(stiffness, force)`` scales [-]: the map relative to its mean values."""
        sigma, fc = self.draw(rng, targets)
        return sigma / np.mean(self.sigma), fc / np.mean(self.fc)


@dataclass(frozen=True)
class FrictionSequence:
    """Given friction, one set per step in the campaign's step order (pass by pass, each
    pass's steps in order — the rows of :attr:`niasa.CampaignResult.steps` for one
    controller), to replay the friction of a measured stage or another campaign's draws.

    Either Dahl parameters, ``sigma`` [N/m] and ``fc`` [N] (the stage's shape factor), for a
    Dahl stage; or ``stiffness_scale`` and ``force_scale`` [-], scales of the stage's own model
    (its ``scaled``), for a stage of any model — the columns a campaign records. No
    randomness: the seed still sets the noise.

    ``niasa.campaign(..., friction=...)`` also takes a sequence of :class:`~niasa.Dahl` models
    or a pandas DataFrame with either pair of columns (e.g. an earlier campaign's
    ``steps`` for one controller) and makes this of it (:meth:`of`).
    """

    sigma: tuple[float, ...] | None = None
    fc: tuple[float, ...] | None = None
    stiffness_scale: tuple[float, ...] | None = None
    force_scale: tuple[float, ...] | None = None

    def __post_init__(self) -> None:
        given = tuple(
            k
            for k in ("sigma", "fc", "stiffness_scale", "force_scale")
            if getattr(self, k) is not None
        )
        if given not in (("sigma", "fc"), ("stiffness_scale", "force_scale")):
            raise ParameterError(
                "invalid friction sequence: give sigma [N/m] and fc [N], or stiffness_scale "
                f"and force_scale [-], one value per step (got {list(given)})",
                "friction",
            )
        names = given
        values = [np.asarray(getattr(self, k), dtype=np.float64).ravel() for k in names]
        if values[0].size == 0 or values[0].size != values[1].size:
            raise ParameterError(
                f"invalid friction sequence: {names[0]} has {values[0].size} values and "
                f"{names[1]} {values[1].size}; give one of each per step",
                "friction",
            )
        units = ("N/m", "N") if names[0] == "sigma" else ("-", "-")
        for k, a, unit in zip(names, values, units, strict=True):
            bad = ~np.isfinite(a) | (a < 0 if k == "sigma" else a <= 0)
            if bad.any():
                i = int(np.flatnonzero(bad)[0])
                limit = ">= 0" if k == "sigma" else "> 0"
                raise ParameterError(
                    f"invalid {k}[{i}] = {a[i]} {unit}: each must be finite and {limit}", k
                )
            object.__setattr__(self, k, tuple(a.tolist()))

    @property
    def steps(self) -> int:
        """Number of steps the sequence gives friction for."""
        return len(self.sigma if self.sigma is not None else self.stiffness_scale or ())

    @classmethod
    def of(cls, friction: Any, shape: float | None = None) -> FrictionSequence:
        """A sequence from a list of :class:`~niasa.Dahl` models (one per step; their shape
        factor must be ``shape``, the stage's, where given) or a DataFrame with columns
        ``sigma``, ``fc`` or ``stiffness_scale``, ``force_scale``."""
        if isinstance(friction, FrictionSequence):
            return friction
        columns = getattr(friction, "columns", None)
        if columns is not None:
            for pair in (("sigma", "fc"), ("stiffness_scale", "force_scale")):
                if set(pair) <= set(columns):
                    values = {k: friction[k].to_numpy(dtype=np.float64) for k in pair}
                    if all(np.isfinite(v).all() for v in values.values()):
                        return cls(**values)
            raise ParameterError(
                f"invalid friction: a DataFrame of per-step friction needs finite columns sigma "
                f"[N/m] and fc [N], or stiffness_scale and force_scale [-]; it has "
                f"{list(columns)}",
                "friction",
            )
        models = list(friction)
        bad = next((m for m in models if not isinstance(m, Dahl)), None)
        if bad is not None or not models:
            raise ParameterError(
                f"invalid friction: a per-step sequence holds Dahl models (got {bad!r}); for a "
                "stage of another model give a DataFrame of stiffness_scale and force_scale",
                "friction",
            )
        other = next((m for m in models if shape is not None and m.shape != shape), None)
        if other is not None:
            raise ParameterError(
                f"invalid friction: {other!r} has the shape factor {other.shape}, the stage's "
                f"is {shape}; a sequence varies sigma and fc, the shape is the stage's",
                "friction",
            )
        return cls(sigma=tuple(m.sigma for m in models), fc=tuple(m.fc for m in models))

    def _check(self, targets: ArrayLike) -> int:
        n = int(np.size(targets))
        if n != self.steps:
            raise ParameterError(
                f"invalid friction: the sequence gives {self.steps} steps' friction, the "
                f"pattern has {n} steps",
                "friction",
            )
        return n

    def draw(
        self, rng: np.random.Generator, targets: ArrayLike, default: FrictionModel | None = None
    ) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
        """Per-step ``(sigma [N/m], fc [N])``, as given (no randomness); a sequence of scales
        times ``default``'s (the stage's Dahl model)."""
        self._check(targets)
        if self.sigma is None or self.fc is None:
            nominal = _nominal(default)
            ks, kf = self.scales(rng, targets)
            return ks * nominal.sigma, kf * nominal.fc
        return np.asarray(self.sigma), np.asarray(self.fc)

    def scales(
        self, rng: np.random.Generator, targets: ArrayLike
    ) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
        """Per-step ``(stiffness, force)`` scales [-], as given."""
        self._check(targets)
        if self.stiffness_scale is None or self.force_scale is None:
            raise ParameterError(
                "invalid friction: the sequence gives Dahl sigma and fc; on a stage of "
                "another friction model it needs stiffness_scale and force_scale [-]",
                "friction",
            )
        return np.asarray(self.stiffness_scale), np.asarray(self.force_scale)


FrictionSpec = (
    FixedFriction | FrictionDistribution | DahlDistribution | FrictionMap | FrictionSequence
)
