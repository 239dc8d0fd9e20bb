//! The truncated normal of a campaign's per-step friction: the standard normal CDF and its
//! inverse, the truncated normal's moments, the fit of the underlying normal to given moments,
//! and the inversion sampler — the same bits on every CPU.
//!
//! Only IEEE-exact operations (+ − × ÷ √, never fused), the project's exponential
//! ([`crate::exp::exp`]) and the pure-Rust `libm` crate's `erf`, `erfc` and `log` are used, so that
//! x86-64 and aarch64 (whose glibc and scipy builds differ in the last bits) draw the same
//! friction from the same uniforms.
//!
//! Accuracy (tested against an independent 50-digit reference, `tests/test_truncated_normal.py`):
//! [`normal_cdf`] within a few ulp over `[-38, 8]` (`erf`/`erfc` of `x/√2` with the rounding of
//! `x/√2` itself corrected to first order, so the tails keep their relative accuracy, unlike
//! `0.5·erfc(-x/√2)` alone, whose error grows as `x²` ulp); [`normal_ppf`] within a few ulp of
//! the exact quantile of the given probability (Acklam's rational start, 1.2e-9, and one Halley
//! step on the residual, computed about the centre when `p` is near ½ and in the tail otherwise).
//! The moments (and so the fit) hold 1e-12 of the standard deviation (measured against
//! quadrature: 8e-13 at worst) when the bounds straddle the centre or the nearer one is within
//! 3 standard deviations of it (the paper's Table 2: the fit within 1e-15 of scipy's); when both
//! lie far in one tail, `E[X²] − M²` cancels and the error grows (about 1e-9 with the nearer bound
//! 20 standard deviations out, 1e-8 at 30), the fit's acceptance being 1e-8.

use crate::error::{finite, non_negative, NiasaError, Result};
use crate::exp::exp;

/// `1/√2` as a double-double: `S_HI + S_LO` to about 107 bits.
const S_HI: f64 = core::f64::consts::FRAC_1_SQRT_2;
/// `1/√2 − S_HI`.
const S_LO: f64 = -4.833_646_656_726_457e-17;
/// `2/√π`, the derivative of `erf` at 0.
const TWO_OVER_SQRT_PI: f64 = core::f64::consts::FRAC_2_SQRT_PI;
/// `1/√(2π)`, the standard normal density at 0.
const INV_SQRT_2PI: f64 = 0.398_942_280_401_432_7;
/// Beyond `|x| = CUT` the standard normal density is 0 in f64 (`e^{-800}`) and the CDF is 0 or 1
/// (`Φ(−40) ≈ 4e-350`, below the smallest subnormal).
const CUT: f64 = 40.0;

/// `(hi, lo)` with `hi + lo = x/√2` to about 2^-105 relative (Dekker's product, no FMA).
fn over_sqrt2(x: f64) -> (f64, f64) {
    const SPLIT: f64 = 134_217_729.0; // 2^27 + 1
    let p = x * S_HI;
    let (cx, cs) = (SPLIT * x, SPLIT * S_HI);
    let (xh, sh) = (cx - (cx - x), cs - (cs - S_HI));
    let (xl, sl) = (x - xh, S_HI - sh);
    let err = ((xh * sh - p) + xh * sl + xl * sh) + xl * sl;
    (p, err + x * S_LO)
}

/// `(z, e)` for `|x| ≤ CUT`: `z` = `x/√2` rounded and `e = (2/√π)·e^{−z²}·(x/√2 − z)`, the
/// first-order change of `erf` between `z` and the exact `x/√2`.
fn erf_argument(x: f64) -> (f64, f64) {
    let (z, lo) = over_sqrt2(x);
    (z, TWO_OVER_SQRT_PI * exp(-(z * z)) * lo)
}

/// `Φ(x) − ½ = ½·erf(x/√2)`, accurate relative to itself (for the centre, `|x| ≤ 1`).
fn half_erf(x: f64) -> f64 {
    let (z, e) = erf_argument(x);
    0.5 * (libm::erf(z) + e)
}

/// `½·erfc(−x/√2)`, which is `Φ(x)`, accurate relative to itself for `x ≤ 0`.
fn half_erfc_neg(x: f64) -> f64 {
    let (z, e) = erf_argument(-x);
    0.5 * (libm::erfc(z) - e)
}

/// The standard normal CDF `Φ(x)` (its complement `1 − Φ(x)` is `Φ(−x)`, exactly by
/// symmetry): `0` below −40, `1` above 40, NaN for NaN. As scipy's `ndtr` chooses: `½ + ½·erf`
/// for `|x| < 1`, `½·erfc` beyond (subtracted from 1 for `x > 1`).
pub fn normal_cdf(x: f64) -> f64 {
    if x.is_nan() {
        x
    } else if x < -CUT {
        0.0
    } else if x > CUT {
        1.0
    } else if x.abs() < 1.0 {
        0.5 + half_erf(x)
    } else if x < 0.0 {
        half_erfc_neg(x)
    } else {
        1.0 - half_erfc_neg(-x)
    }
}

/// The standard normal density `φ(x)` (0 beyond ±40, where it underflows).
fn density(x: f64) -> f64 {
    if x.abs() > CUT {
        0.0
    } else {
        INV_SQRT_2PI * exp(-0.5 * (x * x))
    }
}

/// Acklam's rational approximation of `Φ⁻¹(p)` for `0 < p ≤ ½` (relative error below 1.2e-9).
fn acklam_lower(p: f64) -> f64 {
    const A: [f64; 6] = [
        -3.969_683_028_665_376e1,
        2.209_460_984_245_205e2,
        -2.759_285_104_469_687e2,
        1.383_577_518_672_69e2,
        -3.066_479_806_614_716e1,
        2.506_628_277_459_239,
    ];
    const B: [f64; 5] = [
        -5.447_609_879_822_406e1,
        1.615_858_368_580_409e2,
        -1.556_989_798_598_866e2,
        6.680_131_188_771_972e1,
        -1.328_068_155_288_572e1,
    ];
    const C: [f64; 6] = [
        -7.784_894_002_430_293e-3,
        -3.223_964_580_411_365e-1,
        -2.400_758_277_161_838,
        -2.549_732_539_343_734,
        4.374_664_141_464_968,
        2.938_163_982_698_783,
    ];
    const D: [f64; 4] = [
        7.784_695_709_041_462e-3,
        3.224_671_290_700_398e-1,
        2.445_134_137_142_996,
        3.754_408_661_907_416,
    ];
    let horner = |c: &[f64], t: f64| c.iter().fold(0.0, |acc, &k| acc * t + k);
    if p < 0.02425 {
        let q = libm::sqrt(-2.0 * libm::log(p));
        horner(&C, q) / (horner(&D, q) * q + 1.0)
    } else {
        let q = p - 0.5;
        let r = q * q;
        horner(&A, r) * q / (horner(&B, r) * r + 1.0)
    }
}

/// One Halley step for `Φ(x) = target` given the residual `f = Φ(x) − target`.
fn halley(x: f64, f: f64) -> f64 {
    let d = density(x);
    if d == 0.0 {
        return x;
    }
    let u = f / d;
    x - u / (1.0 + 0.5 * x * u)
}

/// The standard normal quantile `Φ⁻¹(p)`: `−∞` at 0, `+∞` at 1, NaN outside `[0, 1]`.
///
/// For `¼ ≤ p ≤ ¾` the residual of the refinement is `½·erf(x/√2) − (p − ½)` (both sides
/// accurate relative to `p − ½`, which is exact there), so that a quantile near 0 keeps its
/// relative accuracy; otherwise the lower tail `q = min(p, 1 − p)` (`1 − p` exact) is inverted
/// with the residual `½·erfc(−x/√2) − q`, and the sign restored.
pub fn normal_ppf(p: f64) -> f64 {
    if p.is_nan() || !(0.0..=1.0).contains(&p) {
        return f64::NAN;
    }
    if p == 0.0 {
        return f64::NEG_INFINITY;
    }
    if p == 1.0 {
        return f64::INFINITY;
    }
    let r = p - 0.5;
    if r.abs() <= 0.25 {
        let x = acklam_lower(p.min(1.0 - p));
        let x = if r > 0.0 { -x } else { x };
        return halley(x, half_erf(x) - r);
    }
    let q = p.min(1.0 - p);
    let x = acklam_lower(q);
    let x = halley(x, half_erfc_neg(x) - q);
    if r > 0.0 {
        -x
    } else {
        x
    }
}

/// The standard truncated normal's moments on `[a, b]` (standardised bounds, `a < b`) and their
/// derivatives with respect to `a` and `b`.
struct Standard {
    /// Mean `M`.
    mean: f64,
    /// Variance `V = E[X²] − M²`.
    var: f64,
    /// `∂M/∂a`, `∂M/∂b`, `∂V/∂a`, `∂V/∂b`.
    dmean: [f64; 2],
    dvar: [f64; 2],
}

impl Standard {
    /// With `Z = Φ(b) − Φ(a)` (from the upper tail when `a > 0`), `M = (φ(a) − φ(b))/Z`,
    /// `E[X²] = 1 + (aφ(a) − bφ(b))/Z`; `∂E[X^k]/∂a = φ(a)/Z·(E[X^k] − a^k)`,
    /// `∂E[X^k]/∂b = φ(b)/Z·(b^k − E[X^k])`. Bounds beyond ±40 act as ±40 (the density is 0
    /// there in f64), so that every term stays finite.
    fn new(a: f64, b: f64) -> Standard {
        let (a, b) = (a.clamp(-CUT, CUT), b.clamp(-CUT, CUT));
        let z = if a > 0.0 {
            normal_cdf(-a) - normal_cdf(-b)
        } else {
            normal_cdf(b) - normal_cdf(a)
        };
        let (pa, pb) = (density(a) / z, density(b) / z);
        let mean = pa - pb;
        let second = 1.0 + (a * pa - b * pb);
        let dmean = [pa * (mean - a), pb * (b - mean)];
        let dsecond = [pa * (second - a * a), pb * (b * b - second)];
        Standard {
            mean,
            var: second - mean * mean,
            dmean,
            dvar: [
                dsecond[0] - 2.0 * mean * dmean[0],
                dsecond[1] - 2.0 * mean * dmean[1],
            ],
        }
    }
}

/// A normal of `loc` and `scale` truncated to `[low, high]` (one unit for all four).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct TruncatedNormal {
    /// Centre of the underlying normal.
    pub loc: f64,
    /// Standard deviation of the underlying normal (0: every draw is `loc`).
    pub scale: f64,
    /// Lower bound.
    pub low: f64,
    /// Upper bound.
    pub high: f64,
}

/// Iterations of the moment fit's Newton solve at most (it converges in about 5–10).
const FIT_ITERATIONS: usize = 100;
/// Halvings of one Newton step at most before the solve stops.
const FIT_HALVINGS: usize = 60;
/// Largest residual (relative to `std`) a fit may leave: beyond it no normal has the moments.
const FIT_TOLERANCE: f64 = 1e-8;
/// Smallest variance of the standardised truncation a fit may end at: `E[X²] − M²` is the
/// difference of terms of order 1, so below it the residual is rounding noise (the bounds are
/// then within about 0.3 % of a standard deviation of the normal: the truncation is uniform to
/// within 1e-6, and `std` within 1e-6 of the uniform's, or beyond it).
const FIT_MIN_VARIANCE: f64 = 1e-6;

impl TruncatedNormal {
    /// Standardised bounds `((low − loc)/scale, (high − loc)/scale)`.
    fn bounds(&self) -> (f64, f64) {
        (
            (self.low - self.loc) / self.scale,
            (self.high - self.loc) / self.scale,
        )
    }

    /// The truncated distribution's own `(mean, std)`.
    pub fn moments(&self) -> (f64, f64) {
        if self.scale == 0.0 {
            return (self.loc, 0.0);
        }
        let (a, b) = self.bounds();
        let s = Standard::new(a, b);
        (
            self.loc + self.scale * s.mean,
            self.scale * libm::sqrt(s.var),
        )
    }

    /// The normal whose truncation to `[low, high]` has the given `mean` and `std` (the sample
    /// statistics a table reports). `std = 0` gives `loc = mean`, `scale = 0`.
    ///
    /// A damped Newton solve for `(loc, scale)` in units of `std` about `mean`, started at
    /// `(mean, std)`: each step is halved until the residual's largest component decreases
    /// (at most 60 times), and the solve stops when it is below 1e-16, when no halving helps,
    /// or after 100 steps. The same operations on every CPU, so the same bits.
    ///
    /// Errors: a non-finite argument or `std < 0` (named), bounds that do not contain `mean`
    /// (`low`), `mean` on a bound when `std > 0` (`mean`), and a `std` no normal truncated to
    /// the bounds has (`std`: the residual stays above 1e-8 of `std`, or the solve ends where
    /// the truncation is uniform to within 1e-6 and its moments are rounding noise).
    pub fn fit(mean: f64, std: f64, low: f64, high: f64) -> Result<TruncatedNormal> {
        for (name, value) in [("mean", mean), ("std", std), ("low", low), ("high", high)] {
            finite(name, value, "")?;
        }
        non_negative("std", std, "")?;
        if !(low <= mean && mean <= high) {
            return Err(NiasaError::Inconsistent {
                name: "low",
                reason: format!("the bounds [{low}, {high}] must contain mean = {mean}"),
            });
        }
        if std == 0.0 {
            return Ok(TruncatedNormal {
                loc: mean,
                scale: 0.0,
                low,
                high,
            });
        }
        if !(low < mean && mean < high) {
            return Err(NiasaError::Inconsistent {
                name: "mean",
                reason: format!(
                    "{mean} must lie strictly inside [{low}, {high}] when std = {std} > 0"
                ),
            });
        }
        let (a0, b0) = ((low - mean) / std, (high - mean) / std);
        // The residuals (truncated mean − target, truncated std − target, in units of std) and
        // their Jacobian with respect to the standardised (loc, scale).
        let eval = |mu: f64, s: f64| {
            let (a, b) = ((a0 - mu) / s, (b0 - mu) / s);
            let m = Standard::new(a, b);
            let sd = libm::sqrt(m.var);
            let f = [mu + s * m.mean, s * sd - 1.0];
            let jac = [
                [
                    1.0 - (m.dmean[0] + m.dmean[1]),
                    m.mean - (a * m.dmean[0] + b * m.dmean[1]),
                ],
                [
                    -(m.dvar[0] + m.dvar[1]) / (2.0 * sd),
                    sd - (a * m.dvar[0] + b * m.dvar[1]) / (2.0 * sd),
                ],
            ];
            (f, jac)
        };
        let size = |f: [f64; 2]| f[0].abs().max(f[1].abs());
        let (mut mu, mut s) = (0.0, 1.0);
        let (mut f, mut jac) = eval(mu, s);
        for _ in 0..FIT_ITERATIONS {
            if size(f).is_nan() || size(f) <= 1e-16 {
                break;
            }
            let det = jac[0][0] * jac[1][1] - jac[0][1] * jac[1][0];
            let dmu = (jac[0][1] * f[1] - jac[1][1] * f[0]) / det;
            let ds = (jac[1][0] * f[0] - jac[0][0] * f[1]) / det;
            let mut step = 1.0;
            let mut accepted = None;
            for _ in 0..FIT_HALVINGS {
                let (m2, s2) = (mu + step * dmu, s + step * ds);
                if s2 > 0.0 {
                    let (f2, jac2) = eval(m2, s2);
                    if size(f2) < size(f) {
                        accepted = Some((m2, s2, f2, jac2));
                        break;
                    }
                }
                step *= 0.5;
            }
            match accepted {
                Some((m2, s2, f2, jac2)) => (mu, s, f, jac) = (m2, s2, f2, jac2),
                None => break,
            }
        }
        let (a, b) = ((a0 - mu) / s, (b0 - mu) / s);
        if !(size(f) <= FIT_TOLERANCE && Standard::new(a, b).var >= FIT_MIN_VARIANCE) {
            return Err(NiasaError::Inconsistent {
                name: "std",
                reason: format!(
                    "{std}: no normal truncated to [{low}, {high}] has mean {mean} and that \
                     standard deviation"
                ),
            });
        }
        Ok(TruncatedNormal {
            loc: mean + mu * std,
            scale: s * std,
            low,
            high,
        })
    }

    /// Checks a distribution given by its parameters (finite, `scale ≥ 0`, `low ≤ high`).
    pub fn new(loc: f64, scale: f64, low: f64, high: f64) -> Result<TruncatedNormal> {
        for (name, value) in [("loc", loc), ("scale", scale), ("low", low), ("high", high)] {
            finite(name, value, "")?;
        }
        non_negative("scale", scale, "")?;
        if low > high {
            return Err(NiasaError::Inconsistent {
                name: "low",
                reason: format!("{low} must not exceed high = {high}"),
            });
        }
        Ok(TruncatedNormal {
            loc,
            scale,
            low,
            high,
        })
    }

    /// Draws by inversion of uniforms `u` in `[0, 1)`: `Φ⁻¹` of `u` mapped onto
    /// `[Φ(a), Φ(b)]` (on the upper tail, `−Φ⁻¹` onto `[Φ(−b), Φ(−a)]`, when both standardised
    /// bounds are above the centre, so that no precision is lost), times `scale` plus `loc`,
    /// clipped to `[low, high]`. `scale = 0` gives `loc` clipped.
    pub fn sample(&self, u: &[f64]) -> Vec<f64> {
        let clip = |x: f64| x.max(self.low).min(self.high);
        if self.scale == 0.0 {
            return vec![clip(self.loc); u.len()];
        }
        let (a, b) = self.bounds();
        let upper = a > 0.0;
        let (pa, pb) = if upper {
            (normal_cdf(-b), normal_cdf(-a))
        } else {
            (normal_cdf(a), normal_cdf(b))
        };
        let width = pb - pa;
        u.iter()
            .map(|&u| {
                let z = if upper {
                    -normal_ppf(pb - u * width)
                } else {
                    normal_ppf(pa + u * width)
                };
                clip(self.loc + self.scale * z)
            })
            .collect()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Fails if Φ or Φ⁻¹ lose their symmetry, their limits, or their agreement with each
    /// other (a wrong coefficient or branch of the quantile).
    #[test]
    fn cdf_and_quantile_invert_each_other() {
        assert_eq!(normal_cdf(0.0), 0.5);
        assert_eq!(normal_cdf(-41.0), 0.0);
        assert_eq!(normal_cdf(41.0), 1.0);
        assert!(normal_cdf(f64::NAN).is_nan());
        assert_eq!(normal_ppf(0.0), f64::NEG_INFINITY);
        assert_eq!(normal_ppf(1.0), f64::INFINITY);
        assert!(normal_ppf(1.5).is_nan() && normal_ppf(-0.1).is_nan());
        assert_eq!(normal_ppf(0.5), 0.0);
        // Where Φ(x) < ½ or so (above, p near 1 holds x only to ulp(1)/φ(x)).
        for k in 1..2000 {
            let x = -37.0 + 38.0 * (k as f64) / 2000.0;
            let p = normal_cdf(x);
            let back = normal_ppf(p);
            assert!(
                (back - x).abs() <= 1e-13 * x.abs().max(1.0),
                "{x} -> {p} -> {back}"
            );
        }
    }

    /// Fails if the moment fit does not reproduce the moments it was given, or accepts moments
    /// no truncated normal has.
    #[test]
    fn fit_reproduces_its_moments() {
        for (mean, std, low, high) in [
            (8.66e6, 1.84e6, 3.46e6, 15.47e6),
            (0.64, 0.18, 0.39, 2.13),
            (0.5, 0.01, 0.45, 0.55),
            (1.04, 0.035, 1.0, 1.5),
        ] {
            let tn = TruncatedNormal::fit(mean, std, low, high).unwrap();
            let (m, s) = tn.moments();
            assert!((m - mean).abs() <= 1e-12 * std, "{tn:?}: {m} vs {mean}");
            assert!((s - std).abs() <= 1e-12 * std, "{tn:?}: {s} vs {std}");
            let x = tn.sample(&[0.0, 0.3, 0.999_999]);
            assert!(x.iter().all(|&x| (low..=high).contains(&x)), "{x:?}");
        }
        let err = TruncatedNormal::fit(0.5, 0.5, 0.4, 0.6).unwrap_err();
        assert!(
            matches!(err, NiasaError::Inconsistent { name: "std", .. }),
            "{err}"
        );
        for (mean, std, low, high, name) in [
            (f64::NAN, 1.0, 0.0, 2.0, "mean"),
            (1.0, -1.0, 0.0, 2.0, "std"),
            (3.0, 1.0, 0.0, 2.0, "low"),
            (2.0, 1.0, 0.0, 2.0, "mean"),
        ] {
            let err = TruncatedNormal::fit(mean, std, low, high).unwrap_err();
            let got = match err {
                NiasaError::InvalidParameter { name, .. }
                | NiasaError::Inconsistent { name, .. } => name,
                _ => "",
            };
            assert_eq!(got, name, "{err}");
        }
    }
}
