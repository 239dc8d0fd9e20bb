//! Elastoplastic friction (Dupont, Hayward, Armstrong and Altpeter, IEEE TAC 47(5), 2002).
//!
//! A LuGre-like bristle deflection `z` \[m\] whose plastic (drifting) part is switched off below
//! the breakaway deflection `z_ba`: `dz/dt = v (1 - α(z, v) z / z_ss(v))`, `z_ss(v) = sgn(v)
//! g(v) / sigma0`, `g(v) = fc + (fs - fc) exp(-(v/vs)^2)` and `F = sigma0 z + sigma1 dz/dt +
//! sigma2 v`. With `w = sgn(v) z` and `z_max = g(v) / sigma0`, the paper's α is 0 for
//! `w <= z_ba` (which includes motion against the deflection, `w < 0`: purely elastic
//! pre-sliding), `½ sin(π (w - (z_max + z_ba)/2) / (z_max - z_ba)) + ½` in between, and 1 for
//! `w >= z_max`. Below breakaway the model is a spring, so small oscillations trace closed loops
//! and a held force never drifts (unlike Dahl and LuGre).
//!
//! **Scheme.** For the velocity `v = dx/h` held over a substep, `dw/dd = 1 - α(w) w / z_max`
//! along the travelled distance `d = |dx|`, autonomous in `w`. Integrated over the substep's
//! distance in three pieces: the elastic piece (`w < z_ba`, `w += d`) and the saturated piece
//! (`w >= z_max`, `w = z_max + (w - z_max) exp(-d / z_max)`) exactly, and the transition
//! (`z_ba < w < z_max`) implicitly in `u = w / z_max`, on sub-intervals of at most
//! [`TRANSITION_STEP`]: backward Euler (`u₁ = u₀ + δ f(u₁)`, solved by safeguarded Newton: the
//! residual is strictly increasing in `u₁` and brackets its root in `[u₀, min(1, u₀ + δ)]`)
//! with one Richardson extrapolation (`2 BE(δ/2, δ/2) - BE(δ)`, second order; its stability
//! function `2/(1 - z/2)² - 1/(1 - z)` vanishes as `z → -∞`, so it stays L-stable, and the
//! result is kept in `[u₀, 1]`). Beyond [`TRANSITION_STEP`] × 20 of travel in one substep the
//! remainder is one backward-Euler interval (the state is then at the sliding value to
//! rounding), and within 1e-6 of the sliding value the approach is the exponential it tends to. The stiff approach to `z_max` (rate `|v| / z_max` ≈ 1e6 1/s while sliding)
//! meets no explicit step. Travels below 0.02 `z_max` (the settling regime) take one
//! trapezoidal step instead (implicit, second order, one solve). The micro-damping uses the
//! substep's mean rate, as LuGre's does (`lugre.rs` explains why). Convergence in substeps
//! against scipy's Radau on a driven mass in closed loop is in `tests/test_elastoplastic.py`.
//!
//! **Cost.** Both implicit steps share one Newton solver ([`implicit`]) that starts with the
//! linearised step and stops on a bound of Newton's quadratic convergence, so a settling
//! substep costs two evaluations of α (at `u₀` and once after); α's sine is its Taylor series
//! (no argument reduction: the phase stays within ±π/2). With a flat Stribeck curve (`fs ==
//! fc`, the matched model) `z_max` and α's constants are the state's, not the substep's.

use super::lugre::{check_f0, LuGre};
use super::{FrictionModel, FrictionState};
use crate::error::{non_negative, NiasaError, Result};
use crate::exp::exp;

/// Largest implicit sub-interval of the transition, in units of `z_max` \[-\].
pub const TRANSITION_STEP: f64 = 0.1;

/// Travel up to which the transition takes one trapezoidal step instead of the extrapolated
/// backward Euler, in units of `z_max` \[-\]: there `δ |f'| <= 0.1` (`|f'| < 5` for a breakaway
/// share up to 0.5), far inside the trapezoidal rule's non-oscillating range `δ |f'| < 2`,
/// and one implicit solve replaces three (the settling regime: nanometre substeps).
const TRAPEZOIDAL_TRAVEL: f64 = 0.02;

/// Within this of the sliding value, `1 - u <= NEAR_SLIDING` \[-\], the transition is the
/// exponential approach `1 - u ← (1 - u) e^{-δ}` (exact to a relative `~10 (1 - u)` in the
/// rate, as `α = 1 - O((1 - u)²)` there): steady sliding costs one exponential per substep.
const NEAR_SLIDING: f64 = 1e-6;

/// Most extrapolated sub-intervals per substep \[-\]: beyond `TRANSITION_STEP × this` of
/// travel the state is within rounding of the sliding value anyway, and the remaining distance
/// is taken as one backward-Euler (L-stable) interval.
const TRANSITION_INTERVALS: usize = 20;

/// Parameters of the elastoplastic model (SI units).
#[derive(Debug, Clone, Copy, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Deserialize, serde::Serialize))]
pub struct Elastoplastic {
    /// Bristle stiffness `sigma0` \[N/m\].
    pub sigma0: f64,
    /// Micro-damping `sigma1` \[N·s/m\].
    pub sigma1: f64,
    /// Viscous friction `sigma2` \[N·s/m\].
    pub sigma2: f64,
    /// Coulomb level `fc` \[N\].
    pub fc: f64,
    /// Stiction level `fs` \[N\], `fs >= fc`.
    pub fs: f64,
    /// Stribeck velocity `vs` \[m/s\].
    pub vs: f64,
    /// Breakaway deflection `z_ba` \[m\], `0 <= z_ba < fc / sigma0`.
    pub z_ba: f64,
}

impl Elastoplastic {
    /// Builds and validates an elastoplastic model.
    pub fn new(
        sigma0: f64,
        sigma1: f64,
        sigma2: f64,
        fc: f64,
        fs: f64,
        vs: f64,
        z_ba: f64,
    ) -> Result<Self> {
        let m = Self {
            sigma0,
            sigma1,
            sigma2,
            fc,
            fs,
            vs,
            z_ba,
        };
        m.validate()?;
        Ok(m)
    }

    /// `g(v)` \[N\]: the steady sliding friction at velocity `v` \[m/s\] (Stribeck curve,
    /// LuGre's).
    #[inline(always)]
    pub fn g(&self, v: f64) -> f64 {
        self.lugre().g(v)
    }

    /// The model's LuGre part: its parameters without the breakaway deflection.
    #[inline(always)]
    pub fn lugre(&self) -> LuGre {
        LuGre {
            sigma0: self.sigma0,
            sigma1: self.sigma1,
            sigma2: self.sigma2,
            fc: self.fc,
            fs: self.fs,
            vs: self.vs,
        }
    }
}

/// The transition's shape for one sliding deflection: `z_max` and α's constants, computed
/// once per substep (once per state when the Stribeck curve is flat, `fs == fc`, where
/// `z_max = fc / sigma0` whatever the velocity).
#[derive(Debug, Clone, Copy, PartialEq)]
struct Transition {
    /// Sliding deflection `z_max` \[m\].
    z_max: f64,
    /// `1 / z_max` \[1/m\].
    inv_z_max: f64,
    /// `z_ba / z_max` \[-\], below 1.
    beta: f64,
    /// `π / (1 - β)` \[-\]: α's phase per unit of `u`.
    k: f64,
    /// `(1 + β) / 2` \[-\]: the `u` where α = ½.
    mid: f64,
    /// `k²/2 + k` \[-\]: a bound on `|f''|` over the transition, `f(u) = 1 - α(u) u`
    /// (`|α''| <= k²/2`, `|α'| <= k/2`, `u <= 1`).
    curvature: f64,
}

impl Transition {
    /// For sliding force `g` \[N\] (`z_max = g / sigma0`), bristle stiffness `sigma0` \[N/m\]
    /// and breakaway deflection `z_ba` \[m\] < `z_max`.
    #[inline(always)]
    fn new(g: f64, sigma0: f64, z_ba: f64) -> Self {
        let inv_z_max = sigma0 / g;
        let beta = z_ba * inv_z_max;
        let k = std::f64::consts::PI / (1.0 - beta);
        Self {
            z_max: g / sigma0,
            inv_z_max,
            beta,
            k,
            mid: 0.5 * (1.0 + beta),
            curvature: 0.5 * k * k + k,
        }
    }

    /// `α(u)` and `dα/du` for `u = w / z_max` (the derivative to 6e-13 k: it only steers the
    /// solvers' Newton steps).
    #[inline(always)]
    fn alpha(&self, u: f64) -> (f64, f64) {
        if u <= self.beta {
            (0.0, 0.0)
        } else if u >= 1.0 {
            (1.0, 0.0)
        } else {
            let theta = self.k * (u - self.mid);
            let y = theta * theta;
            (
                0.5 * sin_series(theta, y) + 0.5,
                0.5 * self.k * cos_series(y),
            )
        }
    }
}

/// `sin θ` for `|θ| <= π/2` and `y = θ²`: its Taylor series to `θ²¹` (the remainder is below
/// 2e-18; within 3 ulp of the correctly rounded sine), in Estrin's scheme (a short chain).
/// α's phase never leaves this range, so no argument reduction is needed; plain arithmetic,
/// so the same bits on every CPU.
#[inline(always)]
fn sin_series(theta: f64, y: f64) -> f64 {
    const C: [f64; 10] = [
        -1.0 / 6.0,
        1.0 / 120.0,
        -1.0 / 5040.0,
        1.0 / 362880.0,
        -1.0 / 39916800.0,
        1.0 / 6227020800.0,
        -1.0 / 1307674368000.0,
        1.0 / 355687428096000.0,
        -1.0 / 121645100408832000.0,
        1.0 / 51090942171709440000.0,
    ];
    let (y2, y4) = (y * y, y * y * (y * y));
    let low = (C[0] + C[1] * y) + y2 * (C[2] + C[3] * y);
    let high = (C[4] + C[5] * y) + y2 * (C[6] + C[7] * y);
    let q = (low + y4 * high) + y4 * y4 * (C[8] + C[9] * y);
    theta + theta * y * q
}

/// `cos θ` for `|θ| <= π/2` and `y = θ²`, to 6e-13 (its Taylor series to `θ¹⁶`).
#[inline(always)]
fn cos_series(y: f64) -> f64 {
    const C: [f64; 8] = [
        -1.0 / 2.0,
        1.0 / 24.0,
        -1.0 / 720.0,
        1.0 / 40320.0,
        -1.0 / 3628800.0,
        1.0 / 479001600.0,
        -1.0 / 87178291200.0,
        1.0 / 20922789888000.0,
    ];
    let (y2, y4) = (y * y, y * y * (y * y));
    let low = (C[0] + C[1] * y) + y2 * (C[2] + C[3] * y);
    let high = (C[4] + C[5] * y) + y2 * (C[6] + C[7] * y);
    1.0 + y * (low + y4 * high)
}

/// The implicit step of `du/dδ = f(u) = 1 - α(u) u` over an interval `δ` from `u0` in the
/// transition: the root `u₁ ∈ [u₀, min(1, u₀ + δ)]` of `r(u₁) = u₁ - u₀ - w (g + f(u₁))`, which
/// is backward Euler for `w = δ`, `g = 0` and the trapezoidal rule for `w = δ/2`, `g = f(u₀)`.
/// `at_u0` is `(α, dα/du)` at `u₀`.
///
/// `r` is strictly increasing (`r' = 1 + w (α' u + α) >= 1`), so the root is bracketed, and
/// `|r''| <= w M` with `M` = [`Transition::curvature`]. Newton from `u₀` (its first step is the
/// linearised implicit step), safeguarded by bisection, stops once the error left after a step
/// `c`, at most `(w M / 2) (1.01 c)²` (and the approximate derivative's share, below 1e-20
/// there), is bounded four times over below an eighth of `u`'s ulp: the root to rounding,
/// typically after one evaluation beyond `u₀` in the settling regime.
#[inline(always)]
fn implicit(u0: f64, delta: f64, w: f64, g: f64, at_u0: (f64, f64), tr: &Transition) -> f64 {
    let residual =
        |u: f64, (a, da): (f64, f64)| (u - u0 - w * (g + 1.0 - a * u), 1.0 + w * (da * u + a));
    let settle = 2.0 * w * tr.curvature;
    let (mut lo, mut hi) = (u0, (u0 + delta).min(1.0));
    let mut u = u0;
    let (mut r, mut dr) = residual(u0, at_u0);
    for _ in 0..60 {
        if r == 0.0 {
            return u;
        }
        if r > 0.0 {
            hi = u;
        } else {
            lo = u;
        }
        let c = r / dr;
        let newton = u - c;
        if settle * c * c <= 0.125 * f64::EPSILON * u || c.abs() <= 4.0 * f64::EPSILON * u {
            return newton.clamp(lo, hi);
        }
        let next = if newton > lo && newton < hi {
            newton
        } else {
            0.5 * (lo + hi)
        };
        if hi - lo <= 4.0 * f64::EPSILON * hi {
            return next;
        }
        u = next;
        (r, dr) = residual(u, tr.alpha(u));
    }
    u
}

/// One backward-Euler interval `δ` from `u0` (`at_u0` = `(α, dα/du)` there; see [`implicit`]).
#[inline(always)]
fn backward_euler(u0: f64, delta: f64, at_u0: (f64, f64), tr: &Transition) -> f64 {
    implicit(u0, delta, delta, 0.0, at_u0, tr)
}

/// One trapezoidal interval `δ` from `u0` (implicit, second order; see [`implicit`]).
#[inline(always)]
fn trapezoidal(u0: f64, delta: f64, tr: &Transition) -> f64 {
    let at_u0 = tr.alpha(u0);
    implicit(u0, delta, 0.5 * delta, 1.0 - at_u0.0 * u0, at_u0, tr)
}

/// The deflection in the direction of motion after travelling `d` \[m\] from `w` \[m\] in
/// transition `tr` with breakaway deflection `z_ba` \[m\] (see the module's scheme).
#[inline(always)]
fn travel(mut w: f64, mut d: f64, tr: &Transition, z_ba: f64) -> f64 {
    let z_max = tr.z_max;
    if w < z_ba {
        let step = d.min(z_ba - w);
        w += step;
        d -= step;
        if d <= 0.0 {
            return w;
        }
    }
    if w >= z_max {
        return z_max + (w - z_max) * exp(-d * tr.inv_z_max);
    }
    let (mut u, delta) = (w * tr.inv_z_max, d * tr.inv_z_max);
    // (A travel up to TRAPEZOIDAL_TRAVEL < TRANSITION_STEP is one sub-interval.)
    if delta <= TRAPEZOIDAL_TRAVEL && 1.0 - u > NEAR_SLIDING {
        return trapezoidal(u, delta, tr) * z_max;
    }
    let n = ((delta / TRANSITION_STEP).ceil() as usize).clamp(1, TRANSITION_INTERVALS);
    let step = (delta / n as f64).min(TRANSITION_STEP);
    let mut left = delta;
    for _ in 0..n {
        if 1.0 - u <= NEAR_SLIDING {
            return z_max * (1.0 - (1.0 - u) * exp(-left));
        }
        let at_u = tr.alpha(u);
        let quarter = backward_euler(u, 0.5 * step, at_u, tr);
        let half = backward_euler(quarter, 0.5 * step, tr.alpha(quarter), tr);
        u = (2.0 * half - backward_euler(u, step, at_u, tr)).clamp(u, 1.0);
        left -= step;
    }
    if left > 0.0 {
        if 1.0 - u <= NEAR_SLIDING {
            return z_max * (1.0 - (1.0 - u) * exp(-left));
        }
        u = backward_euler(u, left, tr.alpha(u), tr);
    }
    u * z_max
}

impl FrictionModel for Elastoplastic {
    type State = ElastoplasticState;

    /// LuGre's parameters (checked by LuGre's check), then the breakaway deflection's.
    fn validate(&self) -> Result<()> {
        self.lugre().validate()?;
        non_negative("z_ba", self.z_ba, "m")?;
        if self.z_ba >= self.fc / self.sigma0 {
            return Err(NiasaError::InvalidParameter {
                name: "z_ba",
                value: self.z_ba,
                unit: "m",
                reason: "the breakaway deflection must be below the sliding deflection fc/sigma0",
            });
        }
        Ok(())
    }

    /// A state at rest with `z = f0 / sigma0`, remembered direction the sign of `f0`.
    fn state(&self, f0: f64) -> Result<ElastoplasticState> {
        self.validate()?;
        check_f0(f0, self.fs)?;
        Ok(ElastoplasticState::new(
            *self,
            f0 / self.sigma0,
            f0,
            if f0 < 0.0 { -1.0 } else { 1.0 },
        ))
    }

    fn force_bound(&self) -> f64 {
        self.fs
    }

    /// `sigma0 × stiffness`, `sigma1 × sqrt(stiffness)` (the bristles' damping ratio kept),
    /// `fc, fs × force`, `z_ba × force / stiffness` (its ratio to `fc / sigma0` kept); `sigma2`
    /// and `vs` kept.
    fn scaled(&self, stiffness: f64, force: f64) -> Result<Self> {
        let l = self.lugre().scaled(stiffness, force)?;
        let z_ba = self.z_ba * force / stiffness;
        Elastoplastic::new(l.sigma0, l.sigma1, l.sigma2, l.fc, l.fs, l.vs, z_ba)
    }
}

/// Running state of an elastoplastic model.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ElastoplasticState {
    model: Elastoplastic,
    /// Bristle deflection z \[m\].
    z: f64,
    /// Friction force over the last substep \[N\].
    force: f64,
    /// Remembered direction of motion, ±1.
    s: f64,
    /// The transition of every velocity when the Stribeck curve is flat (`fs == fc`).
    flat: Option<Transition>,
    /// The last substep's duration `h` \[s\] and `sigma1 / h` \[N/m\] (the micro-damping per
    /// deflection over a substep; NaN before the first).
    damping: (f64, f64),
}

impl ElastoplasticState {
    fn new(model: Elastoplastic, z: f64, force: f64, s: f64) -> Self {
        // g(v) = fc + 0 · exp(-(v/vs)²) = fc exactly.
        let flat =
            (model.fs == model.fc).then(|| Transition::new(model.fc, model.sigma0, model.z_ba));
        Self {
            model,
            z,
            force,
            s,
            flat,
            damping: (f64::NAN, 0.0),
        }
    }

    /// Bristle deflection z \[m\].
    pub fn z(&self) -> f64 {
        self.z
    }
}

impl FrictionState for ElastoplasticState {
    type Model = Elastoplastic;

    #[inline(always)]
    fn advance(&mut self, dx: f64, h: f64) {
        let m = &self.model;
        if dx == 0.0 {
            self.force = m.sigma0 * self.z;
            return;
        }
        let v = dx / h;
        self.s = if dx < 0.0 { -1.0 } else { 1.0 };
        let tr = match self.flat {
            Some(tr) => tr,
            None => Transition::new(m.g(v), m.sigma0, m.z_ba),
        };
        if self.damping.0 != h {
            self.damping = (h, m.sigma1 / h);
        }
        let z0 = self.z;
        self.z = self.s * travel(self.s * z0, dx.abs(), &tr, m.z_ba);
        self.force = m.sigma0 * self.z + self.damping.1 * (self.z - z0) + m.sigma2 * v;
    }

    #[inline(always)]
    fn force(&self) -> f64 {
        self.force
    }

    /// `sigma0 (1 - α w / z_max)` at `z_max = fs / sigma0` (slow motion) in the remembered
    /// direction.
    fn slope(&self) -> f64 {
        let m = &self.model;
        let tr = Transition::new(m.fs, m.sigma0, m.z_ba);
        let u = self.s * self.z * tr.inv_z_max;
        m.sigma0 * (1.0 - tr.alpha(u).0 * u).max(0.0)
    }

    fn reparametrised(&self, model: &Elastoplastic) -> Self {
        if *model == self.model {
            return *self;
        }
        let f = (self.model.sigma0 * self.z).clamp(-model.fs, model.fs);
        Self::new(*model, f / model.sigma0, f, self.s)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn model() -> Elastoplastic {
        Elastoplastic::new(8.66e6, 0.0, 0.0, 0.64, 0.8, 1e-3, 0.5 * 0.64 / 8.66e6).unwrap()
    }

    #[test]
    fn below_breakaway_it_is_a_spring_and_closes_its_loops() {
        let m = model();
        let mut st = m.state(0.0).unwrap();
        let h = 1.0 / 32000.0;
        // 20 nm forward, back and forth 1,000 times by ±5 nm: the force comes back exactly.
        for _ in 0..100 {
            st.advance(0.2e-9, h);
        }
        let held = st.force();
        assert!((held - m.sigma0 * 20e-9).abs() < 1e-9, "{held}");
        for _ in 0..1000 {
            st.advance(5e-9, h);
            st.advance(-5e-9, h);
        }
        assert!((st.force() - held).abs() < 1e-9, "{} vs {held}", st.force());
    }

    #[test]
    fn sliding_settles_on_the_stribeck_curve() {
        let m = model();
        let mut st = m.state(0.0).unwrap();
        let (v, h) = (0.05, 1.0 / 32000.0);
        for _ in 0..200 {
            st.advance(v * h, h);
        }
        assert!((st.force() - m.g(v)).abs() < 1e-9, "{}", st.force());
        for _ in 0..200 {
            st.advance(-v * h, h);
        }
        assert!((st.force() + m.g(v)).abs() < 1e-9);
    }

    #[test]
    fn transition_converges_to_a_fine_rk4() {
        // From z_ba, 60 nm of travel at 0.2 mm/s in one substep against RK4 in 100,000 steps.
        let m = model();
        let v = 2e-4;
        let tr = Transition::new(m.g(v), m.sigma0, m.z_ba);
        let z_max = tr.z_max;
        let d = 60e-9;
        let f = |w: f64| 1.0 - tr.alpha(w / z_max).0 * w / z_max;
        let (mut w, n) = (m.z_ba, 100_000);
        let dd = d / n as f64;
        for _ in 0..n {
            let k1 = f(w);
            let k2 = f(w + 0.5 * dd * k1);
            let k3 = f(w + 0.5 * dd * k2);
            let k4 = f(w + dd * k3);
            w += dd / 6.0 * (k1 + 2.0 * k2 + 2.0 * k3 + k4);
        }
        let got = travel(m.z_ba, d, &tr, m.z_ba);
        // Extrapolated backward Euler on sub-intervals of 0.1 z_max: 7e-4 z_max when written.
        assert!((got - w).abs() < 1e-3 * z_max, "{got} vs {w}");
        // The same travel over 100 substeps (sub-intervals 14 times shorter): second order.
        let mut fine = m.z_ba;
        for _ in 0..100 {
            fine = travel(fine, 0.01 * d, &tr, m.z_ba);
        }
        assert!((fine - w).abs() < 0.02 * (got - w).abs(), "{fine} vs {w}");
        assert!(got < z_max && w < z_max);
    }

    /// Fails if a coefficient of the series is wrong or the series is cut too short for the
    /// phase's range (the sine to 3 ulp, the derivative's cosine to 6e-13).
    #[test]
    fn alpha_series_match_libm_over_the_transition() {
        let half_pi = std::f64::consts::FRAC_PI_2;
        for j in 0..=20_000 {
            let theta = half_pi * (j as f64 / 10_000.0 - 1.0);
            let y = theta * theta;
            let sin = libm::sin(theta);
            assert!(
                (sin_series(theta, y) - sin).abs() <= 3.0 * f64::EPSILON * sin.abs().max(1e-300),
                "{theta}"
            );
            assert!((cos_series(y) - libm::cos(theta)).abs() <= 6e-13, "{theta}");
        }
    }

    #[test]
    fn rejects_bad_parameters_with_names() {
        let e = Elastoplastic::new(8.66e6, 0.0, 0.0, 0.64, 0.8, 1e-3, 1e-7).unwrap_err();
        assert!(e.to_string().contains("z_ba"), "{e}");
        let e = Elastoplastic::new(8.66e6, 0.0, 0.0, 0.64, 0.5, 1e-3, 0.0).unwrap_err();
        assert!(e.to_string().contains("fs"), "{e}");
        assert!(model().state(0.9).is_err());
    }
}
