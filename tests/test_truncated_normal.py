"""The truncated normal of the per-step friction draws (niasa-core's ``truncated_normal.rs``,
``niasa.variation.TruncatedNormal``): the standard normal CDF and quantile against an independent
50-digit reference (``decimal``: the series of erf and the continued fraction of erfc) and against
scipy, the moments against ``scipy.stats.truncnorm``, the moment fit against the least-squares
fit on scipy's moments it replaced, and the sampler's tail-side rule.

Accuracy stated (and asserted) here: Φ within 4e-16 relative (measured 2.8e-16) over
[-37.5, 8.3], tails included (the rounding of x/√2 is corrected); Φ⁻¹ within 6e-16 relative
(measured 2.0e-16) of the exact quantile of the given probability for p in [1e-300, 1)
(|x| ≥ 1e-4; absolute 1e-19 nearer the centre).
"""

from __future__ import annotations

from decimal import Decimal, localcontext

import niasa
import numpy as np
import pytest
from niasa import _core

PI = Decimal("3.14159265358979323846264338327950288419716939937510582097494459")
DIGITS = 60


def _erfc_half(x: float | Decimal) -> Decimal:
    """``Φ(x) = erfc(−x/√2)/2`` to about 50 digits: for ``|x/√2| < 3`` the series
    ``erf(z) = 2/√π·e^{−z²}·Σ 2^n z^{2n+1}/(1·3···(2n+1))`` (all terms positive), beyond it
    ``erfc(|z|) = e^{−z²}/√π · 1/(z + ½/(z + 1/(z + 3/2/(z + …))))``, evaluated from 600 terms
    (converged to far below 1e-50 for |z| ≥ 3: checked by ``test_reference_is_converged``)."""
    with localcontext() as ctx:
        ctx.prec = DIGITS
        z = -Decimal(x) / Decimal(2).sqrt()
        if abs(z) < 3:
            term = total = z
            n = 0
            while abs(term) > Decimal(10) ** -(DIGITS + 5) * abs(total):
                n += 1
                term = term * 2 * z * z / (2 * n + 1)
                total += term
            return (1 - 2 / PI.sqrt() * (-z * z).exp() * total) / 2
        a = abs(z)
        tail = Decimal(0)
        for k in range(600, 0, -1):
            tail = (Decimal(k) / 2) / (a + tail)
        erfc = (-a * a).exp() / PI.sqrt() / (a + tail)
        return erfc / 2 if z > 0 else 1 - erfc / 2


def _quantile(p: float, start: float) -> Decimal:
    """The exact quantile of the double ``p`` (to about 50 digits): Newton on :func:`_erfc_half`
    from ``start``."""
    with localcontext() as ctx:
        ctx.prec = DIGITS
        x = Decimal(start)
        target = Decimal(p)
        for _ in range(4):
            density = (-x * x / 2).exp() / (2 * PI).sqrt()
            x -= (_erfc_half(x) - target) / density
        return x


def _relative(value: float, exact: Decimal) -> float:
    return float(abs(Decimal(value) - exact) / abs(exact))


CDF_POINTS = np.concatenate(
    [
        np.linspace(-37.5, 8.3, 401),
        np.random.default_rng(3).uniform(-6.0, 6.0, 200),
        [-1.0, -0.999999, 1e-300, 1e-8, 0.5, 0.9999999, 1.0, 1.0000001, -20.123],
    ]
)


def test_reference_is_converged():
    """Fails if the 50-digit reference itself is wrong: the series and the continued fraction
    must agree where both converge (|z| = 3, at 90 digits the series loses nothing), and
    Φ(0) = ½, Φ(−x) = 1 − Φ(x)."""
    x = -3.0 * 2**0.5
    with localcontext() as ctx:
        ctx.prec = 90
        z = -Decimal(x) / Decimal(2).sqrt()
        term = total = z
        for n in range(1, 400):
            term = term * 2 * z * z / (2 * n + 1)
            total += term
        series = (1 - 2 / PI.sqrt() * (-z * z).exp() * total) / 2
    assert abs(series - _erfc_half(x)) / series < Decimal(10) ** -50
    assert _erfc_half(0.0) == Decimal("0.5")
    assert abs(_erfc_half(1.5) + _erfc_half(-1.5) - 1) < Decimal(10) ** -45


def test_normal_cdf_against_a_50_digit_reference():
    """Fails if Φ loses accuracy anywhere on [-37.5, 8.3]: a wrong branch or constant, or the
    tails' error growing with x² (the uncorrected ``0.5·erfc(-x/√2)``, as scipy's ``ndtr``,
    is 2e-13 off at -37)."""
    got = _core.normal_cdf(CDF_POINTS)
    errors = np.array([_relative(g, _erfc_half(x)) for g, x in zip(got, CDF_POINTS, strict=True)])
    worst = int(np.argmax(errors))
    assert errors.max() < 4e-16, (CDF_POINTS[worst], errors.max())


def test_normal_cdf_limits_and_nan():
    """Fails if Φ is not 0 and 1 beyond ±40, exactly ½ at 0, or hides a NaN."""
    got = _core.normal_cdf(np.array([-np.inf, -41.0, 0.0, 41.0, np.inf, np.nan]))
    assert got[:5].tolist() == [0.0, 0.0, 0.5, 1.0, 1.0] and np.isnan(got[5])


QUANTILE_POINTS = np.concatenate(
    [
        np.logspace(-300, np.log10(0.4999), 300),
        np.linspace(0.01, 0.99, 197),
        1.0 - np.logspace(-16, -1, 60),
        [0.5 - 1e-10, 0.5 + 1e-6, 0.25, 0.75, 0.02425, 0.9757],
    ]
)


def test_normal_ppf_against_a_50_digit_reference():
    """Fails if Φ⁻¹ is not the exact quantile of the given probability to 6e-16 relative (an
    inaccurate start not refined, a residual that cancels near ½ or in the upper half)."""
    got = _core.normal_ppf(QUANTILE_POINTS)
    worst = 0.0
    for p, x in zip(QUANTILE_POINTS, got, strict=True):
        exact = _quantile(float(p), float(x))
        if abs(exact) < Decimal("1e-4"):
            assert float(abs(Decimal(x) - exact)) < 1e-19, (p, x, exact)
        else:
            worst = max(worst, _relative(float(x), exact))
            assert worst < 6e-16, (p, x, exact)


def test_normal_ppf_limits_and_invalid():
    """Fails if Φ⁻¹ gives a number outside [0, 1] or at NaN, or wrong infinities at 0 and 1."""
    got = _core.normal_ppf(np.array([0.0, 0.5, 1.0, -0.1, 1.1, np.nan]))
    assert got[:3].tolist() == [-np.inf, 0.0, np.inf] and np.isnan(got[3:]).all()


def test_normal_cdf_and_ppf_against_scipy():
    """Fails if Φ, Φ⁻¹ differ from scipy's ``ndtr``/``ndtri`` by more than scipy's own error
    (a few ulp in the body; ``ndtr``'s tail error grows to 2.4e-13 at -37)."""
    from scipy.special import ndtr, ndtri

    x = np.linspace(-37.0, 8.0, 20001)
    cdf = _core.normal_cdf(x)
    rel = np.abs(cdf - ndtr(x)) / ndtr(x)
    assert rel[np.abs(x) <= 3].max() < 3e-15 and rel.max() < 5e-13
    p = np.concatenate([np.logspace(-300, -0.31, 5000), np.linspace(0.01, 0.99, 5001)])
    ref = ndtri(p)
    mask = np.abs(ref) > 1e-3
    assert (np.abs(_core.normal_ppf(p) - ref)[mask] / np.abs(ref[mask])).max() < 2e-15


DISTRIBUTIONS = {
    "table-2-sigma": (8.66e6, 1.84e6, 3.46e6, 15.47e6),
    "table-2-fc": (0.64, 0.18, 0.39, 2.13),
    "relative-sigma": (1.0, 1.84 / 8.66, 3.46 / 8.66, 15.47 / 8.66),
    "relative-fc": (1.0, 0.18 / 0.64, 0.39 / 0.64, 2.13 / 0.64),
    "narrow": (0.5, 0.01, 0.45, 0.55),
    "both-bounds-above-centre": (1.04, 0.035, 1.0, 1.5),
    "one-sided-wide": (2.0, 1.5, 0.0, 100.0),
    "near-uniform": (0.5, 0.055, 0.4, 0.6),
}


def _scipy_fit(mean: float, std: float, low: float, high: float) -> tuple[float, float]:
    """niasa 0.1's fit (the one this replaced): least squares on scipy.stats.truncnorm's
    moments in units of std about the mean."""
    from scipy import optimize, stats

    def residual(p: np.ndarray) -> list[float]:
        loc, scale = p[0] * std + mean, np.exp(p[1]) * std
        d = stats.truncnorm((low - loc) / scale, (high - loc) / scale, loc=loc, scale=scale)
        return [(d.mean() - mean) / std, (d.std() - std) / std]

    fit = optimize.least_squares(residual, [0.0, 0.0], xtol=1e-14, ftol=1e-14, gtol=1e-14)
    return float(fit.x[0] * std + mean), float(np.exp(fit.x[1]) * std)


@pytest.mark.parametrize("name", list(DISTRIBUTIONS))
def test_moment_fit_agrees_with_the_scipy_fit(name):
    """Fails if the core's Newton fit of loc and scale differs from the least-squares fit on
    scipy's truncnorm moments by more than 1e-12 relative (a wrong moment or Jacobian term
    would stop it short or elsewhere), or its moments are not the ones asked for according to
    scipy."""
    from scipy import stats

    mean, std, low, high = DISTRIBUTIONS[name]
    tn = niasa.variation.TruncatedNormal(mean, std, low, high)
    loc, scale = _scipy_fit(mean, std, low, high)
    assert tn.loc == pytest.approx(loc, rel=1e-12, abs=1e-12 * std)
    assert tn.scale == pytest.approx(scale, rel=1e-12)
    d = stats.truncnorm((low - tn.loc) / tn.scale, (high - tn.loc) / tn.scale, tn.loc, tn.scale)
    assert d.mean() == pytest.approx(mean, rel=1e-12, abs=1e-12 * std)
    assert d.std() == pytest.approx(std, rel=1e-11)
    m, s = _core.truncated_normal_moments(tn.loc, tn.scale, low, high)
    assert m == pytest.approx(d.mean(), rel=1e-13, abs=1e-13 * std)
    assert s == pytest.approx(d.std(), rel=1e-11)


@pytest.mark.parametrize(
    ("args", "parameter"),
    [
        ((0.5, 0.5, 0.4, 0.6), "std"),  # wider than any distribution on the bounds
        ((0.5, 0.0578, 0.4, 0.6), "std"),  # beyond the uniform's 0.0577
        ((1.0, -0.1, 0.0, 2.0), "std"),
        ((float("nan"), 0.1, 0.0, 2.0), "mean"),
        ((1.0, float("inf"), 0.0, 2.0), "std"),
        ((1.0, 0.1, float("-inf"), 2.0), "low"),
        ((3.0, 0.1, 0.0, 2.0), "low"),
        ((2.0, 0.1, 0.0, 2.0), "mean"),
    ],
)
def test_impossible_or_invalid_moments_are_parameter_errors(args, parameter):
    """Fails if moments no truncated normal has, or invalid numbers, give a distribution, a
    panic or an error that does not name the argument."""
    with pytest.raises(niasa.ParameterError) as err:
        niasa.variation.TruncatedNormal(*args)
    assert err.value.parameter == parameter, str(err.value)


@pytest.mark.parametrize("name", ["table-2-fc", "both-bounds-above-centre"])
def test_sampler_is_the_documented_transform(name):
    """Fails if a draw is not, bit for bit, Φ⁻¹ of the uniform mapped onto [Φ(a), Φ(b)] (on the
    upper tail, -Φ⁻¹ onto [Φ(-b), Φ(-a)], when both standardised bounds are above the centre:
    the second case), times scale plus loc, clipped; or if it consumes other uniforms than
    ``rng.random(n)``."""
    tn = niasa.variation.TruncatedNormal(*DISTRIBUTIONS[name])
    u = np.random.default_rng(11).random(2000)
    a, b = (tn.low - tn.loc) / tn.scale, (tn.high - tn.loc) / tn.scale
    assert (a > 0) == (name == "both-bounds-above-centre")
    if a > 0:
        pa, pb = _core.normal_cdf(np.array([-b, -a]))
        z = -_core.normal_ppf(pb - u * (pb - pa))
    else:
        pa, pb = _core.normal_cdf(np.array([a, b]))
        z = _core.normal_ppf(pa + u * (pb - pa))
    expected = np.clip(tn.loc + tn.scale * z, tn.low, tn.high)
    rng = np.random.default_rng(11)
    assert np.array_equal(tn.sample(rng, 2000), expected)
    assert rng.random() == np.random.default_rng(11).random(2001)[-1]


def test_a_fixed_distribution_draws_no_uniforms():
    """Fails if std = 0 consumes uniforms (the seeding rule: the next distribution's draws
    would move) or gives anything but the mean."""
    rng = np.random.default_rng(2)
    fixed = niasa.variation.TruncatedNormal(0.5, 0.0, 0.5, 0.5).sample(rng, 10)
    assert fixed.tolist() == [0.5] * 10
    assert rng.random() == np.random.default_rng(2).random()
