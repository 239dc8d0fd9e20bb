//! Generalized Maxwell-slip friction (Lampaert, Al-Bender and Swevers, IEEE TAC 48(10), 2003;
//! Al-Bender, Lampaert and Swevers, IEEE TAC 50(11), 2005).
//!
//! `N` elements in parallel, element `i` with stiffness `k_i` \[N/m\] and Coulomb slip force
//! `f_i` \[N\]. Its slip level follows the Stribeck curve, `s_i(v) = f_i (1 + (fs_ratio - 1)
//! exp(-(v/vs)^2))`. An element **sticks** (`dF_i/dt = k_i v`) until its force reaches
//! `s_i(v)`, then **slips** under the rate law `dF_i/dt = sgn(v) C_i (1 - sgn(v) F_i / s_i(v))`
//! until the velocity reverses, when every element sticks again. `C_i = C f_i / Σ f` shares the
//! attraction `C` \[N/s\] so that every element relaxes with the time constant `s(v) / C`
//! (`s(v) = Σ s_i(v)`). The force is `F = Σ F_i + sigma1 ΔF_el / (K h) + sigma2 v` with
//! `K = Σ k_i` and `ΔF_el` the substep's change of `Σ F_i`: the micro-damping acts on the
//! stiffness-weighted mean deflection rate (`sigma1 v` while every element sticks).
//!
//! Pre-sliding is Maxwell-slip's (hysteresis with return-point memory, no drift); sliding has
//! the Stribeck curve and frictional lag. **Scheme**, exact for the velocity `v = dx/h` held
//! over a substep: a sticking element moves with `dx` until it reaches `s_i(v)` (where the
//! rate law's right side is zero, so it then stays there); a slipping element relaxes
//! exponentially in time, `F_i(h) = σ s_i + (F_i - σ s_i) exp(-C_i h / s_i)` (`σ = sgn(v)`). With
//! `fs_ratio = 1` and no damping, the model is [`MaxwellSlip`] with the same elements, sample
//! for sample (tested below).
//!
//! The arithmetic (the rate law's check, the per-substep constants, the Stribeck factor and
//! the step) is niasa-control's (`gms.rs`, generic over the float, run here in f64): one
//! source for the plant's friction and the drive's feedforward.

use super::{Dahl, FrictionModel, FrictionState, MaxwellSlip, MAX_ELEMENTS};
use crate::error::Result;
use niasa_control::gms::{step, stribeck_at, GmsStep};
use niasa_control::GmsModel;

/// Parameters of a generalized Maxwell-slip model (SI units).
#[derive(Debug, Clone, Copy, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Deserialize, serde::Serialize))]
pub struct GeneralizedMaxwellSlip {
    /// The elements (stiffnesses \[N/m\] and Coulomb slip forces \[N\]).
    #[cfg_attr(feature = "serde", serde(flatten))]
    pub elements: MaxwellSlip,
    /// Micro-damping `sigma1` \[N·s/m\].
    pub sigma1: f64,
    /// Viscous friction `sigma2` \[N·s/m\].
    pub sigma2: f64,
    /// Stribeck velocity `vs` \[m/s\].
    pub vs: f64,
    /// Stiction over Coulomb slip force `fs_ratio` \[-\], `>= 1`.
    pub fs_ratio: f64,
    /// Attraction parameter `C` of the sliding rate law \[N/s\].
    pub attraction: f64,
}

impl GeneralizedMaxwellSlip {
    /// Builds and validates a model from element stiffnesses \[N/m\], Coulomb slip forces \[N\] and
    /// the rate-law parameters.
    pub fn new(
        stiffness: &[f64],
        slip_force: &[f64],
        sigma1: f64,
        sigma2: f64,
        vs: f64,
        fs_ratio: f64,
        attraction: f64,
    ) -> Result<Self> {
        let m = Self {
            elements: MaxwellSlip::new(stiffness, slip_force)?,
            sigma1,
            sigma2,
            vs,
            fs_ratio,
            attraction,
        };
        m.validate()?;
        Ok(m)
    }

    /// Elements on `dahl`'s virgin curve ([`MaxwellSlip::matching`]) with the given rate-law
    /// parameters.
    pub fn matching(
        dahl: &Dahl,
        elements: usize,
        sigma1: f64,
        sigma2: f64,
        vs: f64,
        fs_ratio: f64,
        attraction: f64,
    ) -> Result<Self> {
        let e = MaxwellSlip::matching(dahl, elements)?;
        Self::new(
            e.stiffness(),
            e.slip_force(),
            sigma1,
            sigma2,
            vs,
            fs_ratio,
            attraction,
        )
    }

    /// The Stribeck factor `s(v) / Σ f` \[-\] at velocity `v` \[m/s\].
    #[inline(always)]
    pub fn stribeck(&self, v: f64) -> f64 {
        self.stribeck_at(v / self.vs)
    }

    /// The Stribeck factor at `r = v / vs` \[-\].
    #[inline(always)]
    fn stribeck_at(&self, r: f64) -> f64 {
        stribeck_at(self.fs_ratio, r)
    }

    /// The constants of niasa-control's step for a substep of `h` \[s\], with `rate = C / Σ f`
    /// \[1/s\] (`C_i / f_i`) and `inv_k = 1 / Σ k_i` \[m/N\]. Out of line and cold: formed once
    /// per substep duration, so that the substep loop carries none of it.
    #[cold]
    #[inline(never)]
    fn step_constants(&self, h: f64) -> GmsStep<f64> {
        let (k, f) = (self.elements.stiffness(), self.elements.slip_force());
        let inv_k = 1.0 / k.iter().sum::<f64>();
        let rate = self.attraction / f.iter().sum::<f64>();
        GmsStep {
            fs_ratio: self.fs_ratio,
            sigma2: self.sigma2,
            period: h,
            per_sample: self.control().per_sample(rate, inv_k, h),
        }
    }

    /// The rate law as niasa-control's (the same numbers).
    #[inline(always)]
    fn control(&self) -> GmsModel {
        GmsModel {
            sigma1: self.sigma1,
            sigma2: self.sigma2,
            vs: self.vs,
            fs_ratio: self.fs_ratio,
            attraction: self.attraction,
        }
    }
}

impl FrictionModel for GeneralizedMaxwellSlip {
    type State = GmsState;

    fn validate(&self) -> Result<()> {
        self.elements.validate()?;
        Ok(self.control().validate()?)
    }

    /// The quasi-static virgin-curve state holding `f0` \[N\], every element sticking: that of
    /// Maxwell-slip with the static slip forces `fs_ratio f_i`, so `|f0| <= fs_ratio Σ f_i`.
    fn state(&self, f0: f64) -> Result<GmsState> {
        self.validate()?;
        let st = self.elements.scaled(1.0, self.fs_ratio)?.state(f0)?;
        let k = self.elements.stiffness();
        let mut force = [0.0; MAX_ELEMENTS];
        for (i, f) in force.iter_mut().enumerate().take(k.len()) {
            *f = k[i] * st.deflection(i);
        }
        Ok(GmsState {
            model: *self,
            st: niasa_control::GmsState {
                element_force: force,
                slipping: 0,
                s: if f0 < 0.0 { -1.0 } else { 1.0 },
                force: force.iter().sum(),
                elastic: force[..k.len()].iter().sum(),
            },
            // Formed again on the first substep with motion (a NaN duration equals none).
            per_substep: self.step_constants(f64::NAN),
        })
    }

    /// The static level `fs_ratio Σ f_i` \[N\].
    fn force_bound(&self) -> f64 {
        self.fs_ratio * self.elements.force_bound()
    }

    /// Stiffnesses × `stiffness`, slip forces and attraction × `force`, `sigma1 ×
    /// sqrt(stiffness)`; `sigma2`, `vs` and `fs_ratio` kept.
    fn scaled(&self, stiffness: f64, force: f64) -> Result<Self> {
        let e = self.elements.scaled(stiffness, force)?;
        Self::new(
            e.stiffness(),
            e.slip_force(),
            self.sigma1 * stiffness.max(0.0).sqrt(),
            self.sigma2,
            self.vs,
            self.fs_ratio,
            self.attraction * force,
        )
    }
}

/// Running state of a generalized Maxwell-slip model: element forces and which slip.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct GmsState {
    model: GeneralizedMaxwellSlip,
    /// niasa-control's state: element forces `F_i` \[N\], bit `i` of `slipping` set when
    /// element `i` slips, remembered direction ±1, friction force over the last substep \[N\]
    /// and `Σ F_i` \[N\] (summed in element order).
    st: niasa_control::GmsState<f64>,
    /// The constants of the last substep with motion, read by niasa-control's step where
    /// they lie: its duration `h` \[s\] (NaN before the first) and, for it, `1 / (h vs)`
    /// \[1/m\], `rate h` \[-\] and `sigma1 / (Σ k_i h)` \[-\], with `fs_ratio` and `sigma2`.
    per_substep: GmsStep<f64>,
}

impl GmsState {
    /// Sum of the element forces \[N\] (the force without the damping terms).
    pub fn elastic_force(&self) -> f64 {
        self.st.elastic
    }
}

impl FrictionState for GmsState {
    type Model = GeneralizedMaxwellSlip;

    #[inline(always)]
    fn advance(&mut self, dx: f64, h: f64) {
        let (m, cache) = (&self.model, &mut self.per_substep);
        // Refreshed only on a substep with motion (one without reads no constant: most of a
        // settled stage's), in place: the step reads the constants from the state.
        let constants = move || {
            let cache = cache; // moved in: the closure is FnOnce, the reference outlives it
            if cache.period != h {
                *cache = m.step_constants(h);
            }
            &*cache
        };
        step(
            &mut self.st,
            m.elements.stiffness(),
            m.elements.slip_force(),
            dx,
            constants,
        );
    }

    #[inline(always)]
    fn force(&self) -> f64 {
        self.st.force
    }

    /// `Σ k_i` over the sticking elements still below their (zero-velocity) slip level.
    fn slope(&self) -> f64 {
        let m = &self.model;
        let (k, f) = (m.elements.stiffness(), m.elements.slip_force());
        (0..k.len())
            .filter(|&i| {
                self.st.slipping & (1 << i) == 0
                    && self.st.s * self.st.element_force[i] < f[i] * m.fs_ratio
            })
            .map(|i| k[i])
            .sum()
    }

    /// The virgin-curve state of the same elastic force (clipped) under the new model, with
    /// the remembered direction kept.
    fn reparametrised(&self, model: &GeneralizedMaxwellSlip) -> Self {
        if *model == self.model {
            return *self;
        }
        let bound = model.force_bound();
        match model.state(self.elastic_force().clamp(-bound, bound)) {
            Ok(mut st) => {
                st.st.s = self.st.s;
                st
            }
            Err(_) => *self,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn dahl() -> Dahl {
        Dahl::new(8.66e6, 0.64, 1.0).unwrap()
    }

    #[test]
    fn without_stribeck_or_damping_it_is_maxwell_slip() {
        let ms = MaxwellSlip::matching(&dahl(), 8).unwrap();
        let gms = GeneralizedMaxwellSlip::matching(&dahl(), 8, 0.0, 0.0, 1e-3, 1.0, 100.0).unwrap();
        let path: Vec<f64> = (0..3000)
            .map(|j| 300e-9 * (j as f64 * 0.01).sin() * (1.0 + j as f64 * 1e-3))
            .collect();
        let times: Vec<f64> = (0..3000).map(|j| j as f64 * 1e-4).collect();
        let a = ms.force_along_path(&path, &[], 0.1).unwrap();
        let b = gms.force_along_path(&path, &times, 0.1).unwrap();
        let worst = a
            .iter()
            .zip(&b)
            .map(|(x, y)| (x - y).abs())
            .fold(0.0, f64::max);
        assert!(worst < 1e-12, "{worst}");
    }

    #[test]
    fn sliding_settles_on_the_stribeck_curve_with_lag() {
        let m = GeneralizedMaxwellSlip::matching(&dahl(), 8, 0.0, 0.0, 1e-3, 1.5, 640.0).unwrap();
        let mut st = m.state(0.0).unwrap();
        let h = 1.0 / 32000.0;
        // Slow sliding: the static level 1.5 fc.
        for _ in 0..2000 {
            st.advance(1e-6 * h, h);
        }
        for _ in 0..32000 {
            st.advance(1e-5 * h, h);
        }
        assert!(
            (st.force() - 0.64 * m.stribeck(1e-5)).abs() < 1e-6,
            "{}",
            st.force()
        );
        // A jump to fast sliding: the force relaxes to fc with time constant s(v)/C = 1 ms.
        let v = 0.05;
        let f0 = st.force();
        for _ in 0..32 {
            st.advance(v * h, h);
        }
        let expected = 0.64 + (f0 - 0.64) * (-1e-3 * 640.0 / 0.64_f64).exp();
        assert!(
            (st.force() - expected).abs() < 1e-9,
            "{} {expected}",
            st.force()
        );
    }

    #[test]
    fn rejects_bad_parameters_with_names() {
        let e = GeneralizedMaxwellSlip::matching(&dahl(), 8, 0.0, 0.0, 1e-3, 0.5, 1.0).unwrap_err();
        assert!(e.to_string().contains("fs_ratio"), "{e}");
        let e = GeneralizedMaxwellSlip::matching(&dahl(), 8, 0.0, 0.0, 1e-3, 1.0, 0.0).unwrap_err();
        assert!(e.to_string().contains("attraction"), "{e}");
    }
}
