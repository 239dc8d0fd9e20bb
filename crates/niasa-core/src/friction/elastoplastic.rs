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
//!
//! The arithmetic (the check, the transition, its series and solvers, `advance`) is
//! niasa-control's (`elastoplastic.rs`, generic over the float, run here in f64): one source
//! for the plant's friction and the drive's feedforward.

use super::lugre::{check_f0, LuGre};
use super::{FrictionModel, FrictionState};
use crate::error::Result;
use niasa_control::elastoplastic::Transition;
use niasa_control::{ElastoplasticModel, ElastoplasticParams};

/// Largest implicit sub-interval of the transition, in units of `z_max` \[-\]
/// (niasa-control's).
pub const TRANSITION_STEP: f64 = niasa_control::elastoplastic::TRANSITION_STEP;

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

    /// The model as niasa-control's (the same numbers).
    #[inline(always)]
    fn control(&self) -> ElastoplasticModel {
        ElastoplasticModel {
            lugre: self.lugre().control(),
            z_ba: self.z_ba,
        }
    }
}

impl FrictionModel for Elastoplastic {
    type State = ElastoplasticState;

    /// LuGre's parameters (checked by LuGre's check), then the breakaway deflection's.
    fn validate(&self) -> Result<()> {
        Ok(self.control().validate()?)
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
    /// niasa-control's coefficients, over the last substep's duration `h` \[s\] (NaN before
    /// the first; `sigma1 / h` formed when `h` changes) and, when the Stribeck curve is flat
    /// (`fs == fc`), with the transition of every velocity.
    p: ElastoplasticParams<f64>,
    /// niasa-control's state: bristle deflection z \[m\], friction force over the last
    /// substep \[N\], remembered direction of motion ±1.
    st: niasa_control::ElastoplasticState<f64>,
}

impl ElastoplasticState {
    fn new(model: Elastoplastic, z: f64, force: f64, s: f64) -> Self {
        // g(v) = fc + 0 · exp(-(v/vs)²) = fc exactly.
        let is_flat = model.fs == model.fc;
        Self {
            model,
            p: ElastoplasticParams {
                lugre: model.lugre().params(f64::NAN),
                z_ba: model.z_ba,
                damping: f64::NAN,
                is_flat,
                flat: if is_flat {
                    Transition::new(model.fc, model.sigma0, model.z_ba)
                } else {
                    Transition::default()
                },
            },
            st: niasa_control::ElastoplasticState { z, force, s },
        }
    }

    /// Bristle deflection z \[m\].
    pub fn z(&self) -> f64 {
        self.st.z
    }
}

impl FrictionState for ElastoplasticState {
    type Model = Elastoplastic;

    #[inline(always)]
    fn advance(&mut self, dx: f64, h: f64) {
        if self.p.lugre.period != h {
            self.p.set_period(h);
        }
        self.p.advance(&mut self.st, dx);
    }

    #[inline(always)]
    fn force(&self) -> f64 {
        self.st.force
    }

    /// `sigma0 (1 - α w / z_max)` at `z_max = fs / sigma0` (slow motion) in the remembered
    /// direction.
    fn slope(&self) -> f64 {
        let m = &self.model;
        let tr = Transition::new(m.fs, m.sigma0, m.z_ba);
        let u = self.st.s * self.st.z * tr.inv_z_max;
        m.sigma0 * (1.0 - tr.alpha(u).0 * u).max(0.0)
    }

    fn reparametrised(&self, model: &Elastoplastic) -> Self {
        if *model == self.model {
            return *self;
        }
        let f = (self.model.sigma0 * self.st.z).clamp(-model.fs, model.fs);
        Self::new(*model, f / model.sigma0, f, self.st.s)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use niasa_control::elastoplastic::{cos_series, sin_series, travel};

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
