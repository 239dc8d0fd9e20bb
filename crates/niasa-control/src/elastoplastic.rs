//! Elastoplastic friction (Dupont, Hayward, Armstrong and Altpeter, IEEE TAC 47(5), 2002):
//! niasa-core's `friction/elastoplastic.rs` `advance`, operation for operation (its scheme,
//! constants and implicit solver are explained there).
//!
//! A LuGre-like bristle deflection `z` whose plastic part is off below the breakaway deflection
//! `z_ba`. With `w = sgn(v) z`, `z_max = g(v) / sigma0` and `u = w / z_max`, `du/dδ = 1 - α(u)
//! u` along the travelled distance `δ = |dx| / z_max`: exact in the elastic (`w < z_ba`) and the
//! saturated (`w >= z_max`) pieces, implicit across the transition (one trapezoidal step for a
//! short travel, else extrapolated backward Euler on sub-intervals of at most 0.1, each solved
//! by safeguarded Newton, at most 60 iterations). `F = sigma0 z + sigma1 Δz / h + sigma2 v`
//! for the velocity `v = dx/h` held over the sample `h`; a sample without motion gives
//! `sigma0 z`.
//!
//! On a drive the step's cost is bounded but not constant: a settling sample (nanometre
//! travel) is one trapezoidal solve of about two α evaluations; a sample crossing the
//! transition takes up to 20 sub-intervals of three solves each.

use crate::error::{non_negative, InvalidParameter, Result};
use crate::lugre::{LuGreModel, LuGreParams};
use crate::Real;

/// Largest implicit sub-interval of the transition, in units of `z_max` [-].
pub const TRANSITION_STEP: f64 = 0.1;
/// Travel up to which the transition takes one trapezoidal step, in units of `z_max` [-].
const TRAPEZOIDAL_TRAVEL: f64 = 0.02;
/// Within this of the sliding value the transition is its exponential approach [-].
const NEAR_SLIDING: f64 = 1e-6;
/// Most extrapolated sub-intervals per sample [-].
const TRANSITION_INTERVALS: usize = 20;

/// An elastoplastic model in SI units (as niasa-core's `Elastoplastic`).
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct ElastoplasticModel {
    /// The LuGre part (`sigma0`, `sigma1`, `sigma2`, `fc`, `fs`, `vs`).
    pub lugre: LuGreModel,
    /// Breakaway deflection `z_ba` (m), `0 <= z_ba < fc / sigma0`.
    pub z_ba: f64,
}

/// The transition's shape for one sliding deflection (niasa-core's `Transition`).
#[derive(Debug, Clone, Copy, PartialEq, Default)]
#[repr(C)]
pub struct Transition<T> {
    /// Sliding deflection `z_max` (m).
    pub z_max: T,
    /// `1 / z_max` [1/m].
    pub inv_z_max: T,
    /// `z_ba / z_max` [-].
    pub beta: T,
    /// `π / (1 - β)` [-].
    pub k: T,
    /// `(1 + β) / 2` [-].
    pub mid: T,
    /// `k²/2 + k` [-].
    pub curvature: T,
}

/// Elastoplastic coefficients for one sample period.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
#[repr(C)]
pub struct ElastoplasticParams<T> {
    /// The LuGre part (its `g(v)`, `sigma0`, `sigma2` and period).
    pub lugre: LuGreParams<T>,
    /// Breakaway deflection `z_ba` (m).
    pub z_ba: T,
    /// `sigma1 / h` [N/m].
    pub damping: T,
    /// Whether the Stribeck curve is flat (`fs == fc`): then `flat` is every velocity's
    /// transition.
    pub is_flat: bool,
    /// The transition at `g = fc` (used when `is_flat`).
    pub flat: Transition<T>,
}

/// Elastoplastic state.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
#[repr(C)]
pub struct ElastoplasticState<T> {
    /// Bristle deflection z (m).
    pub z: T,
    /// Friction force over the last sample (N).
    pub force: T,
    /// Remembered direction of motion, ±1.
    pub s: T,
}

impl<T: Real> Transition<T> {
    /// For sliding force `g` (N), bristle stiffness `sigma0` [N/m] and breakaway deflection
    /// `z_ba` (m) < `g / sigma0`.
    #[inline(always)]
    pub fn new(g: T, sigma0: T, z_ba: T) -> Self {
        let inv_z_max = sigma0 / g;
        let beta = z_ba * inv_z_max;
        let k = T::from_f64(core::f64::consts::PI) / (T::ONE - beta);
        let half = T::from_f64(0.5);
        Self {
            z_max: g / sigma0,
            inv_z_max,
            beta,
            k,
            mid: half * (T::ONE + beta),
            curvature: half * k * k + k,
        }
    }

    /// `α(u)` and `dα/du`.
    #[inline(always)]
    pub fn alpha(&self, u: T) -> (T, T) {
        let half = T::from_f64(0.5);
        if u <= self.beta {
            (T::ZERO, T::ZERO)
        } else if u >= T::ONE {
            (T::ONE, T::ZERO)
        } else {
            let theta = self.k * (u - self.mid);
            let y = theta * theta;
            (
                half * sin_series(theta, y) + half,
                half * self.k * cos_series(y),
            )
        }
    }
}

/// `sin θ` for `|θ| <= π/2`, `y = θ²` (niasa-core's series, Estrin's scheme).
#[inline(always)]
pub fn sin_series<T: Real>(theta: T, y: T) -> T {
    let c = [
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
    ]
    .map(T::from_f64);
    let (y2, y4) = (y * y, y * y * (y * y));
    let low = (c[0] + c[1] * y) + y2 * (c[2] + c[3] * y);
    let high = (c[4] + c[5] * y) + y2 * (c[6] + c[7] * y);
    let q = (low + y4 * high) + y4 * y4 * (c[8] + c[9] * y);
    theta + theta * y * q
}

/// `cos θ` for `|θ| <= π/2`, `y = θ²` (niasa-core's series).
#[inline(always)]
pub fn cos_series<T: Real>(y: T) -> T {
    let c = [
        -1.0 / 2.0,
        1.0 / 24.0,
        -1.0 / 720.0,
        1.0 / 40320.0,
        -1.0 / 3628800.0,
        1.0 / 479001600.0,
        -1.0 / 87178291200.0,
        1.0 / 20922789888000.0,
    ]
    .map(T::from_f64);
    let (y2, y4) = (y * y, y * y * (y * y));
    let low = (c[0] + c[1] * y) + y2 * (c[2] + c[3] * y);
    let high = (c[4] + c[5] * y) + y2 * (c[6] + c[7] * y);
    T::ONE + y * (low + y4 * high)
}

/// The implicit step of `du/dδ = 1 - α(u) u` over `delta` from `u0` (niasa-core's
/// `implicit`: backward Euler for `w = δ`, `g = 0`, trapezoidal for `w = δ/2`, `g = f(u0)`).
#[inline(always)]
fn implicit<T: Real>(u0: T, delta: T, w: T, g: T, at_u0: (T, T), tr: &Transition<T>) -> T {
    let residual =
        |u: T, (a, da): (T, T)| (u - u0 - w * (g + T::ONE - a * u), T::ONE + w * (da * u + a));
    let (eps, four) = (T::EPSILON, T::from_f64(4.0));
    let settle = T::TWO * w * tr.curvature;
    let (mut lo, mut hi) = (u0, (u0 + delta).min(T::ONE));
    let mut u = u0;
    let (mut r, mut dr) = residual(u0, at_u0);
    for _ in 0..60 {
        if r == T::ZERO {
            return u;
        }
        if r > T::ZERO {
            hi = u;
        } else {
            lo = u;
        }
        let c = r / dr;
        let newton = u - c;
        if settle * c * c <= T::from_f64(0.125) * eps * u || c.abs() <= four * eps * u {
            return newton.clamp(lo, hi);
        }
        let next = if newton > lo && newton < hi {
            newton
        } else {
            T::from_f64(0.5) * (lo + hi)
        };
        if hi - lo <= four * eps * hi {
            return next;
        }
        u = next;
        (r, dr) = residual(u, tr.alpha(u));
    }
    u
}

#[inline(always)]
fn backward_euler<T: Real>(u0: T, delta: T, at_u0: (T, T), tr: &Transition<T>) -> T {
    implicit(u0, delta, delta, T::ZERO, at_u0, tr)
}

#[inline(always)]
fn trapezoidal<T: Real>(u0: T, delta: T, tr: &Transition<T>) -> T {
    let at_u0 = tr.alpha(u0);
    let half = T::from_f64(0.5);
    implicit(u0, delta, half * delta, T::ONE - at_u0.0 * u0, at_u0, tr)
}

/// The deflection in the direction of motion after travelling `d` (m) from `w` (m) in
/// transition `tr` with breakaway deflection `z_ba` (m).
#[inline(always)]
pub fn travel<T: Real>(mut w: T, mut d: T, tr: &Transition<T>, z_ba: T) -> T {
    let z_max = tr.z_max;
    if w < z_ba {
        let step = d.min(z_ba - w);
        w = w + step;
        d = d - step;
        if d <= T::ZERO {
            return w;
        }
    }
    if w >= z_max {
        return z_max + (w - z_max) * (-d * tr.inv_z_max).exp();
    }
    let (mut u, delta) = (w * tr.inv_z_max, d * tr.inv_z_max);
    let near = T::from_f64(NEAR_SLIDING);
    if delta <= T::from_f64(TRAPEZOIDAL_TRAVEL) && T::ONE - u > near {
        return trapezoidal(u, delta, tr) * z_max;
    }
    let transition_step = T::from_f64(TRANSITION_STEP);
    // A non-negative whole number (or +∞, NaN): `as usize` saturates as niasa-core's does.
    let n = ((delta / transition_step).ceil().to_f64() as usize).clamp(1, TRANSITION_INTERVALS);
    let step = (delta / T::from_u32(n as u32)).min(transition_step);
    let half = T::from_f64(0.5);
    let mut left = delta;
    for _ in 0..n {
        if T::ONE - u <= near {
            return z_max * (T::ONE - (T::ONE - u) * (-left).exp());
        }
        let at_u = tr.alpha(u);
        let quarter = backward_euler(u, half * step, at_u, tr);
        let halfway = backward_euler(quarter, half * step, tr.alpha(quarter), tr);
        u = (T::TWO * halfway - backward_euler(u, step, at_u, tr)).clamp(u, T::ONE);
        left = left - step;
    }
    if left > T::ZERO {
        if T::ONE - u <= near {
            return z_max * (T::ONE - (T::ONE - u) * (-left).exp());
        }
        u = backward_euler(u, left, tr.alpha(u), tr);
    }
    u * z_max
}

impl ElastoplasticModel {
    /// Checks the model as niasa-core checks its `Elastoplastic` (the one check of both):
    /// LuGre's ([`LuGreModel::validate`]), then `0 <= z_ba < fc / sigma0`.
    pub fn validate(&self) -> Result<()> {
        self.lugre.validate()?;
        let z_ba = non_negative("z_ba", self.z_ba, "m")?;
        if z_ba >= self.lugre.fc / self.lugre.sigma0 {
            return Err(InvalidParameter {
                name: "z_ba",
                value: z_ba,
                unit: "m",
                reason: "the breakaway deflection must be below the sliding deflection fc/sigma0",
            });
        }
        Ok(())
    }
}

impl<T: Real> ElastoplasticParams<T> {
    /// The coefficients of `model` advanced once per `period` (s), validated
    /// ([`ElastoplasticModel::validate`], then `period` > 0); the per-sample constants
    /// (`sigma1 / h`, the flat transition) computed in f64 as niasa-core computes them, and all
    /// rounded to `T`.
    pub fn new(model: &ElastoplasticModel, period: f64) -> Result<Self> {
        model.validate()?;
        let lugre = LuGreParams::<T>::new(&model.lugre, period)?;
        let z_ba = model.z_ba;
        let (fc, sigma0) = (model.lugre.fc, model.lugre.sigma0);
        let flat = Transition::<f64>::new(fc, sigma0, z_ba);
        Ok(Self {
            lugre,
            z_ba: T::from_f64(z_ba),
            damping: T::from_f64(model.lugre.sigma1 / period),
            is_flat: model.lugre.fs == fc,
            flat: Transition {
                z_max: T::from_f64(flat.z_max),
                inv_z_max: T::from_f64(flat.inv_z_max),
                beta: T::from_f64(flat.beta),
                k: T::from_f64(flat.k),
                mid: T::from_f64(flat.mid),
                curvature: T::from_f64(flat.curvature),
            },
        })
    }

    /// The same coefficients advanced over `h` (s) instead: the period and `sigma1 / h`
    /// formed in `T` (niasa-core's plant, whose substep is known only when it advances, runs
    /// it in f64, where it is [`ElastoplasticParams::new`]'s arithmetic).
    #[inline(always)]
    pub fn set_period(&mut self, h: T) {
        self.lugre.period = h;
        self.damping = self.lugre.sigma1 / h;
    }

    /// A state at rest holding `f0` (N) (`|f0| <= fs`), as LuGre's.
    pub fn state(&self, f0: T) -> Result<ElastoplasticState<T>> {
        let st = self.lugre.state(f0)?;
        Ok(ElastoplasticState {
            z: st.z,
            force: st.force,
            s: st.s,
        })
    }

    /// Moves `st` along displacement `dx` (m) held over one period.
    #[inline(always)]
    pub fn advance(&self, st: &mut ElastoplasticState<T>, dx: T) {
        let m = &self.lugre;
        if dx == T::ZERO {
            st.force = m.sigma0 * st.z;
            return;
        }
        let v = dx / m.period;
        st.s = if dx < T::ZERO { -T::ONE } else { T::ONE };
        let tr = if self.is_flat {
            self.flat
        } else {
            Transition::new(m.g(v), m.sigma0, self.z_ba)
        };
        let z0 = st.z;
        st.z = st.s * travel(st.s * z0, dx.abs(), &tr, self.z_ba);
        st.force = m.sigma0 * st.z + self.damping * (st.z - z0) + m.sigma2 * v;
    }

    /// Friction force (N) over the last sample.
    #[inline(always)]
    pub fn force(&self, st: &ElastoplasticState<T>) -> T {
        st.force
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn model() -> ElastoplasticModel {
        ElastoplasticModel {
            lugre: LuGreModel {
                sigma0: 8.66e6,
                sigma1: 0.0,
                sigma2: 0.0,
                fc: 0.64,
                fs: 0.8,
                vs: 1e-3,
            },
            z_ba: 0.5 * 0.64 / 8.66e6,
        }
    }

    /// Fails if the model below breakaway is not a spring whose small loops close (a plastic
    /// part switched on below `z_ba`), or if sliding does not settle on the Stribeck curve.
    #[test]
    fn a_spring_below_breakaway_and_stribeck_when_sliding() {
        let h = 1.0 / 32000.0;
        let p = ElastoplasticParams::<f64>::new(&model(), h).unwrap();
        let mut st = p.state(0.0).unwrap();
        for _ in 0..100 {
            p.advance(&mut st, 0.2e-9);
        }
        let held = p.force(&st);
        assert!((held - 8.66e6 * 20e-9).abs() < 1e-9, "{held}");
        for _ in 0..1000 {
            p.advance(&mut st, 5e-9);
            p.advance(&mut st, -5e-9);
        }
        assert!((p.force(&st) - held).abs() < 1e-9);
        let v = 0.05;
        for _ in 0..200 {
            p.advance(&mut st, v * h);
        }
        assert!(
            (p.force(&st) - p.lugre.g(v)).abs() < 1e-9,
            "{}",
            p.force(&st)
        );
    }

    /// Fails if the α series strays from libm's sine (a wrong coefficient in `T`).
    #[test]
    fn alpha_follows_the_half_sine() {
        let tr = Transition::<f32>::new(0.64, 8.66e6, 3e-8);
        for j in 1..100 {
            let u = tr.beta + (1.0 - tr.beta) * j as f32 / 100.0;
            let want = 0.5 * libm::sinf(tr.k * (u - tr.mid)) + 0.5;
            assert!((tr.alpha(u).0 - want).abs() < 1e-6, "{u}");
        }
    }

    /// Fails if a bad breakaway deflection is taken or refused under another name.
    #[test]
    fn refuses_a_bad_breakaway_by_name() {
        let mut m = model();
        m.z_ba = 0.64 / 8.66e6;
        assert_eq!(
            ElastoplasticParams::<f64>::new(&m, 1e-4).unwrap_err().name,
            "z_ba"
        );
        m.z_ba = -1e-9;
        assert_eq!(
            ElastoplasticParams::<f32>::new(&m, 1e-4).unwrap_err().name,
            "z_ba"
        );
    }
}
