"""Fitting the Dahl model to a friction record: global search, then least squares (paper §5.3).

The paper fits with a genetic algorithm; here scipy's differential evolution (its evolutionary
counterpart) searches globally, with the whole population's costs computed in one call into
niasa-core (``_core.dahl_fit_costs``, interpreter released), and ``least_squares`` refines.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import TYPE_CHECKING, Any

import numpy as np
from numpy.typing import ArrayLike, NDArray
from scipy.optimize import differential_evolution, least_squares
from scipy.stats import norm

from niasa import _core
from niasa._args import integer, real
from niasa._display import eng, html_table
from niasa._plausible import unit_warnings
from niasa._plot import figure_and_axes
from niasa.errors import ParameterError
from niasa.friction import Dahl
from niasa.identify._series import as_series

if TYPE_CHECKING:
    import pandas as pd
    from matplotlib.axes import Axes
    from matplotlib.figure import Figure

__all__ = ["DahlFit", "fit_dahl"]

_UNITS = {"sigma": "N/m", "fc": "N", "shape": "", "f0": "N", "bias": "N"}


@dataclass(frozen=True, eq=False, repr=False)
class DahlFit:
    """Dahl parameters fitted to a friction record, with their uncertainty.

    The model is ``friction ≈ Dahl(sigma, fc, shape).force(position, f0) + bias``.

    Attributes
    ----------
    sigma : float
        Contact stiffness [N/m].
    fc : float
        Coulomb friction level [N].
    shape : float
        Shape factor [-] (fixed unless fitted).
    f0 : float
        Friction at the first sample [N].
    bias : float
        Constant force offset [N] (e.g. amplifier bias).
    rms : float
        Root-mean-square residual [N].
    ci : dict of str to (float, float)
        Confidence interval of each free parameter (``sigma``, ``fc``, ``f0``, ``bias`` and
        ``shape`` when fitted), same units as the parameter.
    stderr : dict of str to float
        Standard error of each free parameter (from the Jacobian, or the bootstrap spread).
    level : float
        Confidence level of ``ci`` [-].
    ci_method : str
        ``"jacobian"`` or ``"bootstrap"``.
    correlation_length : float
        Integrated autocorrelation time of the residuals [samples]: the Jacobian intervals are
        widened by its square root.
    fit_shape : bool
        Whether the shape factor was a free parameter.
    nfev : int
        Forward-model evaluations (global search + refinement).
    success : bool
        Whether the refinement converged and every parameter is identified by the data; when
        not, ``reason`` says why.
    position : ndarray
        The path the model was driven along [m].
    friction : ndarray
        The friction record that was fitted [N].
    fitted : ndarray
        The fitted model along ``position`` [N].
    reason : str
        Why the fit is not a success ("" when it is): a parameter the data do not excite, a
        rank-deficient or ill-conditioned Jacobian, a path without velocity reversal, too few
        independent samples, an exact fit (no residual to estimate uncertainty from), or a
        residual no better than a zero-friction model. The intervals of the parameters it
        concerns are infinite, never of zero width.
    """

    sigma: float
    fc: float
    shape: float
    f0: float
    bias: float
    rms: float
    ci: dict[str, tuple[float, float]]
    stderr: dict[str, float]
    level: float
    ci_method: str
    correlation_length: float
    fit_shape: bool
    nfev: int
    success: bool
    position: NDArray[np.float64] = field(repr=False)
    friction: NDArray[np.float64] = field(repr=False)
    fitted: NDArray[np.float64] = field(repr=False)
    reason: str = ""

    @property
    def dahl(self) -> Dahl:
        """The fitted model as a :class:`~niasa.Dahl`."""
        return Dahl(self.sigma, self.fc, self.shape)

    @property
    def x_c(self) -> float:
        """Pre-rolling length ``fc / sigma`` [m]."""
        return self.fc / self.sigma

    @property
    def residual(self) -> NDArray[np.float64]:
        """``friction − fitted`` [N]."""
        return self.friction - self.fitted

    def to_dict(self) -> dict[str, Any]:
        """Estimates, intervals and fit statistics as plain Python values."""
        out: dict[str, Any] = {
            k: getattr(self, k) for k in ("sigma", "fc", "shape", "f0", "bias", "rms")
        }
        for k, (lo, hi) in self.ci.items():
            out[f"{k}_low"], out[f"{k}_high"] = lo, hi
        out.update(
            level=self.level,
            ci_method=self.ci_method,
            nfev=self.nfev,
            success=self.success,
            reason=self.reason,
        )
        return out

    def _names(self) -> list[str]:
        return ["sigma", "fc", *(["shape"] if self.fit_shape else []), "f0", "bias"]

    def summary(self) -> pd.DataFrame:
        """The estimates with their intervals, one row per parameter: ``parameter``,
        ``estimate``, ``low``, ``high`` (SI units, ``unit``)."""
        import pandas as pd

        nan = (float("nan"), float("nan"))
        return pd.DataFrame(
            [[k, float(getattr(self, k)), *self.ci.get(k, nan), _UNITS[k]] for k in self._names()],
            columns=["parameter", "estimate", "low", "high", "unit"],
        )

    def to_pandas(self) -> pd.DataFrame:
        """The fit as a one-row DataFrame (:meth:`to_dict`'s entries)."""
        import pandas as pd

        return pd.DataFrame([self.to_dict()])

    def __repr__(self) -> str:
        def one(k: str) -> str:
            v, unit = getattr(self, k), _UNITS[k]
            if k not in self.ci:
                return f"{k}={eng(v, unit, 4)}"
            lo, hi = self.ci[k]
            return f"{k}={eng(v, unit, 4)} [{eng(lo, unit)}, {eng(hi, unit)}]"

        status = "" if self.success else f", NOT IDENTIFIED: {self.reason or 'no convergence'}"
        return (
            f"DahlFit({', '.join(one(k) for k in self._names())}, rms={eng(self.rms, 'N')}, "
            f"{self.level:.0%} {self.ci_method} intervals{status})"
        )

    def _repr_html_(self) -> str:
        rows = []
        for k in self._names():
            lo, hi = self.ci.get(k, (float("nan"), float("nan")))
            unit = _UNITS[k]
            rows.append([k, eng(getattr(self, k), unit, 4), eng(lo, unit), eng(hi, unit)])
        rows.append(["rms residual", eng(self.rms, "N"), "", ""])
        status = "identified" if self.success else f"NOT IDENTIFIED: {self.reason}"
        title = f"DahlFit ({self.level:.0%} {self.ci_method} intervals; {status})"
        return html_table(title, rows, ["parameter", "estimate", "low", "high"])

    def plot(
        self,
        ax: Axes | None = None,
        label: str | None = None,
        *,
        scale: float = 1e-6,
        **kwargs: Any,
    ) -> Figure:
        """Measured and fitted force against displacement (the paper's Fig. 6); returns the
        figure.

        Parameters
        ----------
        ax : matplotlib Axes, optional
            Axes to draw on; a new figure otherwise.
        label : str, optional
            Legend text of the fitted curve; by default its σ and Fc.
        **kwargs
            Passed to matplotlib's ``plot`` for the fitted curve (e.g. ``color``).
        scale : float, default 1e-6
            Unit of the displacement axis [m] (1e-6: micrometres).

        Returns
        -------
        matplotlib Figure
        """
        fig, ax = figure_and_axes(ax)
        unit = {1e-9: "nm", 1e-6: "µm", 1e-3: "mm", 1.0: "m"}.get(scale, f"{scale:g} m")
        x = (self.position - self.position[0]) / scale
        ax.plot(x, self.friction, color="0.6", lw=0.6, label="measured")
        style = {"color": "C3", "lw": 1.2, **kwargs}
        if label is None:
            label = f"Dahl fit: σ = {self.sigma / 1e6:.3g} N/µm, Fc = {self.fc:.3g} N"
        ax.plot(x, self.fitted, label=label, **style)
        ax.set_xlabel(f"displacement [{unit}]")
        ax.set_ylabel("friction force [N]")
        ax.legend(loc="best")
        ax.grid(True, alpha=0.3)
        return fig


def _correlation_length(r: NDArray[np.float64]) -> float:
    """Integrated autocorrelation time of ``r`` [samples], summed until the first negative lag."""
    r = r - r.mean()
    n = r.size
    nfft = 1 << (2 * n - 1).bit_length()
    f = np.fft.rfft(r, nfft)
    acf = np.fft.irfft(f * np.conj(f), nfft)[:n]
    if acf[0] <= 0:
        return 1.0
    rho = acf / acf[0]
    neg = np.flatnonzero(rho < 0)
    stop = int(neg[0]) if neg.size else n
    return float(max(1.0, 1.0 + 2.0 * np.sum(rho[1:stop])))


_MIN_SAMPLES_PER_PARAMETER = 10
"""Samples needed per free parameter."""

_MAX_CONDITION = 1e8
"""Largest condition number of the scaled Jacobian for which all parameters count as
identified; beyond it the directions of the smallest singular values are not."""

_SIGNIFICANCE = 1e-3
"""p-value below which the Dahl model must beat a constant force (the zero-friction model),
by an F-test counting every sample as independent (which favours the Dahl model: a fit that
fails it is no better than no friction at all)."""


def _diagnose(
    x: NDArray[np.float64],
    y: NDArray[np.float64],
    resid: NDArray[np.float64],
    jac: NDArray[np.float64],
    names: list[str],
    sigma: float,
    fc: float,
) -> tuple[list[str], set[str]]:
    """Why the data do not identify the fit, and which parameters that concerns."""
    from scipy.stats import f as fisher

    reasons: list[str] = []
    unknown: set[str] = set()
    n, k = x.size, len(names)
    if n < _MIN_SAMPLES_PER_PARAMETER * k:
        reasons.append(
            f"only {n} samples for {k} parameters; need {_MIN_SAMPLES_PER_PARAMETER} per parameter"
        )
        unknown.update(names)
    sse1 = float(resid @ resid)
    sse0 = float(np.sum((y - y.mean()) ** 2))
    if sse1 <= 1e-24 * max(sse0, 1e-300):
        reasons.append("the fit is exact: no residual to estimate the uncertainty from")
        unknown.update(names)
    elif n > k:
        stat = ((sse0 - sse1) / (k - 1)) / (sse1 / (n - k))
        p = float(fisher.sf(stat, k - 1, n - k)) if np.isfinite(stat) else 0.0
        if not p < _SIGNIFICANCE:
            reasons.append(
                f"the residual is no better than a zero-friction (constant force) model: "
                f"rms {np.sqrt(sse1 / n):.3g} N against {np.sqrt(sse0 / n):.3g} N, p = {p:.2g}"
            )
            unknown.update(names)
    dx = np.diff(x)
    moving = np.sign(dx[dx != 0])
    if np.count_nonzero(np.diff(moving)) == 0:
        reasons.append("the path never reverses: fc, f0 and bias cannot be told apart")
        unknown.update({"fc", "f0", "bias"})
    x_c = fc / sigma
    span = float(np.ptp(x))
    if span < x_c:
        reasons.append(
            f"the path (span {span:.3g} m) never leaves pre-rolling (x_c = fc/sigma = "
            f"{x_c:.3g} m): fc is not excited"
        )
        unknown.add("fc")
    step = float(np.median(np.abs(dx))) if dx.size else 0.0
    if step > x_c:
        reasons.append(
            f"pre-rolling (x_c = {x_c:.3g} m) is passed within one sample (median step "
            f"{step:.3g} m): sigma is not excited"
        )
        unknown.add("sigma")
    sv, vt = np.linalg.svd(jac, full_matrices=False)[1:]
    if sv.size == 0 or not np.all(np.isfinite(sv)) or sv[-1] <= sv[0] / _MAX_CONDITION:
        cond = sv[0] / sv[-1] if sv.size and sv[-1] > 0 else np.inf
        weak = np.abs(vt[sv <= sv[0] / _MAX_CONDITION]) > 0.1 if sv.size else []
        hit = {names[j] for j in range(k) if sv.size and np.any(np.asarray(weak)[:, j])}
        reasons.append(
            f"the Jacobian is rank-deficient or ill-conditioned (condition number {cond:.3g}): "
            f"{', '.join(sorted(hit or set(names)))} not determined by the data"
        )
        unknown.update(hit or set(names))
    return reasons, unknown


def _bounds(name: str, value: Any, default: tuple[float, float], unit: str) -> tuple[float, float]:
    if value is None:
        return default
    try:
        lo, hi = (float(v) for v in value)
    except (TypeError, ValueError):
        raise ParameterError(
            f"invalid {name} = {value!r}: must be (low, high) [{unit}]", name
        ) from None
    if not (np.isfinite(lo) and np.isfinite(hi) and 0 < lo < hi):
        raise ParameterError(f"invalid {name} = ({lo}, {hi}) {unit}: need 0 < low < high", name)
    return lo, hi


def fit_dahl(
    position: ArrayLike,
    friction: ArrayLike,
    shape: float = 1.0,
    fit_shape: bool = False,
    *,
    sigma_bounds: tuple[float, float] | None = None,
    fc_bounds: tuple[float, float] | None = None,
    shape_bounds: tuple[float, float] = (0.2, 5.0),
    ci: str = "jacobian",
    level: float = 0.95,
    n_boot: int = 100,
    seed: int = 0,
    popsize: int = 10,
    tol: float = 0.01,
    maxiter: int = 200,
) -> DahlFit:
    """Fit the Dahl model (paper eq. 3) to friction measured along a position path.

    Free parameters: ``sigma``, ``fc``, the friction ``f0`` at the first sample, a constant
    ``bias``, and ``shape`` if ``fit_shape``. Differential evolution searches ``log sigma``,
    ``log fc``, ``f0 / fc`` (and ``log shape``) with the bias at its least-squares value, then
    ``scipy.optimize.least_squares`` refines all of them together.

    Parameters
    ----------
    position : array_like
        Path driving the model [m], e.g. :attr:`Separation.path` (smoothed: sensor noise left in
        the path makes spurious micro-reversals that bias the fit, see
        :data:`~niasa.identify.separation.WINDOW_TIME`).
    friction : array_like
        Friction force at each sample [N], same length.
    shape : float, default 1.0
        Shape factor ``i`` [-]: fixed value, or the search's starting scale if ``fit_shape``.
    fit_shape : bool, default False
        Fit the shape factor too (within ``shape_bounds``).
    sigma_bounds : (float, float), optional
        Search range of sigma [N/m]; default from the data: ``fc`` range over a pre-rolling
        length between 1e-4 and 10 times the path's span.
    fc_bounds : (float, float), optional
        Search range of fc [N]; default 0.2 to 5 times half the friction's peak-to-peak.
    shape_bounds : (float, float), default (0.2, 5.0)
        Search range of the shape factor [-] when fitted.
    ci : {"jacobian", "bootstrap"}, default "jacobian"
        Confidence intervals from the Jacobian at the optimum (normal approximation, standard
        errors widened by the square root of the residuals' correlation length, since the
        residuals are not white), or from a moving-block bootstrap of the residuals (``n_boot``
        refits, blocks of four correlation lengths; percentile intervals).
    level : float, default 0.95
        Confidence level [-], in (0, 1).
    n_boot : int, default 100
        Bootstrap resamples (``ci="bootstrap"`` only).
    seed : int, default 0
        Seed of the global search and of the bootstrap; same seed, same fit.
    popsize : int, default 10
        Differential-evolution population per free parameter.
    tol : float, default 0.01
        Relative convergence tolerance of the global search (refinement follows).
    maxiter : int, default 200
        Generation limit of the global search.

    Returns
    -------
    DahlFit
    """
    x = as_series("position", position, "m")
    y = as_series("friction", friction, "N", x.size)
    if x.size < 10:
        raise ParameterError(f"invalid position: {x.size} samples, need at least 10", "position")
    shape = real("shape", shape)
    for name, value, top in (("popsize", popsize, 1000), ("maxiter", maxiter, 100_000)):
        if (
            isinstance(value, bool)
            or not isinstance(value, int | np.integer)
            or not 1 <= value <= top
        ):
            raise ParameterError(
                f"invalid {name} = {value!r}: must be an integer in [1, {top}]", name
            )
    if not (np.isfinite(real("tol", tol)) and tol >= 0):
        raise ParameterError(f"invalid tol = {tol}: must be finite and >= 0", "tol")
    level = real("level", level)
    if not (np.isfinite(shape) and shape > 0):
        raise ParameterError(f"invalid shape = {shape}: must be finite and > 0", "shape")
    if ci not in ("jacobian", "bootstrap"):
        raise ParameterError(f"invalid ci = {ci!r}: must be 'jacobian' or 'bootstrap'", "ci")
    if not 0 < level < 1:
        raise ParameterError(f"invalid level = {level}: must be in (0, 1)", "level")
    span = float(np.ptp(x))
    half = 0.5 * float(np.ptp(y))
    if span <= 0 or half <= 0:
        raise ParameterError(
            "invalid data: position and friction must both vary to identify friction", "position"
        )
    fcb = _bounds("fc_bounds", fc_bounds, (0.2 * half, 5.0 * half), "N")
    sgb = _bounds(
        "sigma_bounds", sigma_bounds, (fcb[0] / (10 * span), fcb[1] / (1e-4 * span)), "N/m"
    )
    shb = _bounds("shape_bounds", shape_bounds, (0.2, 5.0), "")
    if fit_shape and not shb[0] <= shape <= shb[1]:
        shape = float(np.sqrt(shb[0] * shb[1]))

    # Global search over (log sigma, log fc, r0[, log shape]), bias profiled out.
    de_bounds = [np.log(sgb), np.log(fcb), (-1.0, 1.0)]
    if fit_shape:
        de_bounds.append(np.log(shb))
    nfev = 0

    def rows(z: NDArray[np.float64]) -> NDArray[np.float64]:
        z = np.atleast_2d(z.T).T if z.ndim == 1 else z  # (n_par, S)
        p = np.empty((z.shape[1], 4))
        p[:, 0] = np.exp(z[0])
        p[:, 1] = np.exp(z[1])
        p[:, 2] = np.exp(z[3]) if fit_shape else shape
        p[:, 3] = z[2]
        return p

    def cost(z: NDArray[np.float64]) -> NDArray[np.float64]:
        nonlocal nfev
        p = rows(z.reshape(len(de_bounds), -1))
        nfev += p.shape[0]
        sse, _ = _core.dahl_fit_costs(x, y, np.ascontiguousarray(p))
        return sse

    de = differential_evolution(
        cost,
        de_bounds,
        popsize=popsize,
        tol=tol,
        maxiter=maxiter,
        seed=np.random.default_rng(seed),
        init="sobol",
        polish=False,
        vectorized=True,
        updating="deferred",
    )
    p0 = rows(de.x.reshape(-1, 1))[0]
    _, b0 = _core.dahl_fit_costs(x, y, np.ascontiguousarray(p0.reshape(1, 4)))

    # Refinement over (sigma, fc, r0, bias[, shape]) in scaled units.
    names = ["sigma", "fc", "f0", "bias", *(["shape"] if fit_shape else [])]
    theta0 = np.array([p0[0], p0[1], p0[3], b0[0], *([p0[2]] if fit_shape else [])])
    scale = np.array([p0[0], p0[1], 1.0, max(p0[1], 1e-12), *([1.0] if fit_shape else [])])
    lower = np.array([1e-12, 1e-12, -1.0, -np.inf, *([shb[0]] if fit_shape else [])]) / scale
    upper = np.array([np.inf, np.inf, 1.0, np.inf, *([shb[1]] if fit_shape else [])]) / scale

    def model(theta: NDArray[np.float64], target: NDArray[np.float64]) -> NDArray[np.float64]:
        s, fc, r0, b = theta[:4] * scale[:4]
        sh = theta[4] * scale[4] if fit_shape else shape
        with unit_warnings(False):  # the search visits any stiffness
            model = Dahl(s, fc, sh)
        return model.force(x, float(np.clip(r0, -1.0, 1.0)) * fc) + b - target

    start = np.clip(theta0 / scale, lower + 1e-9, upper - 1e-9)
    ls = least_squares(model, start, args=(y,), bounds=(lower, upper), x_scale=1.0)
    nfev += int(ls.nfev) + int(ls.njev or 0) * len(start)
    theta = ls.x * scale
    fitted = ls.fun + y
    n, k = x.size, len(theta)
    resid = -ls.fun
    rms = float(np.sqrt(np.mean(resid**2)))
    tau = _correlation_length(resid)
    z = float(norm.ppf(0.5 + 0.5 * level))

    def phys(th: NDArray[np.float64]) -> NDArray[np.float64]:
        out = th.copy()
        out[2] = th[2] * th[1]  # r0 -> f0 = r0 * fc
        return out

    est = phys(theta)
    if ci == "jacobian":
        # Covariance in the scaled variables (well conditioned), then to physical units, with
        # f0 = r0 * fc propagated to first order.
        s2 = float(resid @ resid) / max(n - k, 1) * tau
        cov_u = s2 * np.linalg.pinv(ls.jac.T @ ls.jac)
        g = np.diag(scale)
        g[2, 2], g[2, 1] = theta[1], theta[2] * scale[1]
        cov = g @ cov_u @ g.T
        se = np.sqrt(np.clip(np.diag(cov), 0.0, None))
        intervals = {nm: (est[j] - z * se[j], est[j] + z * se[j]) for j, nm in enumerate(names)}
    else:
        n_boot = integer("n_boot", n_boot, 10, 10_000)
        rng = np.random.default_rng(seed)
        block = int(min(max(1, round(4 * tau)), n))
        nblocks = -(-n // block)
        draws = np.empty((n_boot, k))
        for b in range(n_boot):
            starts = rng.integers(0, n - block + 1, size=nblocks)
            idx = (starts[:, None] + np.arange(block)[None, :]).ravel()[:n]
            yb = fitted + resid[idx]
            r = least_squares(model, ls.x, args=(yb,), bounds=(lower, upper), x_scale=1.0)
            nfev += int(r.nfev)
            draws[b] = phys(r.x * scale)
        se = draws.std(axis=0, ddof=1)
        a = 0.5 * (1 - level)
        lo, hi = np.quantile(draws, [a, 1 - a], axis=0)
        intervals = {nm: (float(lo[j]), float(hi[j])) for j, nm in enumerate(names)}
    reasons, unknown = _diagnose(x, y, resid, ls.jac, names, float(est[0]), float(est[1]))
    se = np.asarray(se, dtype=np.float64).copy()
    for j, nm in enumerate(names):
        if nm in unknown:
            intervals[nm] = (-np.inf, np.inf)
            se[j] = np.inf
    return DahlFit(
        sigma=float(est[0]),
        fc=float(est[1]),
        shape=float(est[4]) if fit_shape else float(shape),
        f0=float(est[2]),
        bias=float(est[3]),
        rms=rms,
        ci={nm: (float(lo_), float(hi_)) for nm, (lo_, hi_) in intervals.items()},
        stderr={nm: float(se[j]) for j, nm in enumerate(names)},
        level=float(level),
        ci_method=ci,
        correlation_length=tau,
        fit_shape=bool(fit_shape),
        nfev=nfev,
        success=bool(ls.success) and not reasons,
        position=x,
        friction=y,
        fitted=fitted,
        reason="; ".join(reasons) if reasons else ("" if ls.success else str(ls.message)),
    )
