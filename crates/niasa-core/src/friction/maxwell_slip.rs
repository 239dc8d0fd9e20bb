//! Maxwell-slip friction: `N` elastic-slip elements in parallel (Lampaert, Al-Bender and
//! Swevers, IEEE TAC 48(4), 2003; Al-Bender, Lampaert and Swevers, 2005).
//!
//! Element `i` is a spring of stiffness `k_i` whose deflection `δ_i` follows the motion until
//! its force reaches the slip force `f_i`, then slips: `δ_i ← clamp(δ_i + dx, -w_i, w_i)` with
//! `w_i = f_i / k_i`. This is exact over any displacement, and `F = Σ k_i δ_i`. Unlike Dahl,
//! the model has non-local memory: closing an inner hysteresis loop returns the force to its
//! value at the loop's start (return-point memory).
//!
//! The elements live in a fixed-capacity array ([`MAX_ELEMENTS`]), so that a model is `Copy`
//! and needs no allocation (as an embedded controller or a stage description needs).
//!
//! The state's arithmetic (the virgin-curve start, the step, the force) is niasa-control's
//! (`maxwell_slip.rs`, generic over the float, run here in f64): one source for the plant's
//! friction and the drive's friction observer and feedforward. The state keeps the model's
//! compact elements (no copy of niasa-control's coefficients): the step forms `w_i = f_i /
//! k_i` as it goes.

use super::{Dahl, FrictionModel, FrictionState};
use crate::error::{positive, NiasaError, Result};
use crate::plant::{Plant, PlantState};
use crate::simd::Simd;
use niasa_control::maxwell_slip::{force, step};
use niasa_control::MaxwellSlipParams;

/// Capacity of a [`MaxwellSlip`] model \[elements\].
pub const MAX_ELEMENTS: usize = 32;

/// Parameters of a Maxwell-slip model: element stiffnesses \[N/m\] and slip forces \[N\].
#[derive(Debug, Clone, Copy, PartialEq)]
#[cfg_attr(
    feature = "serde",
    derive(serde::Deserialize, serde::Serialize),
    serde(try_from = "Elements", into = "Elements")
)]
pub struct MaxwellSlip {
    stiffness: [f64; MAX_ELEMENTS],
    slip_force: [f64; MAX_ELEMENTS],
    len: usize,
}

impl MaxwellSlip {
    /// Builds and validates a model from element stiffnesses \[N/m\] and slip forces \[N\] (one
    /// each per element, between 1 and [`MAX_ELEMENTS`] elements, all positive).
    pub fn new(stiffness: &[f64], slip_force: &[f64]) -> Result<Self> {
        if stiffness.len() != slip_force.len() || stiffness.is_empty() {
            return Err(NiasaError::Inconsistent {
                name: "slip_force",
                reason: format!(
                    "{} slip forces for {} stiffnesses (need one per element, at least one)",
                    slip_force.len(),
                    stiffness.len()
                ),
            });
        }
        if stiffness.len() > MAX_ELEMENTS {
            return Err(NiasaError::Inconsistent {
                name: "stiffness",
                reason: format!("{} elements; at most {MAX_ELEMENTS}", stiffness.len()),
            });
        }
        let mut m = Self {
            stiffness: [0.0; MAX_ELEMENTS],
            slip_force: [0.0; MAX_ELEMENTS],
            len: stiffness.len(),
        };
        m.stiffness[..m.len].copy_from_slice(stiffness);
        m.slip_force[..m.len].copy_from_slice(slip_force);
        m.validate()?;
        Ok(m)
    }

    /// Element stiffnesses \[N/m\].
    pub fn stiffness(&self) -> &[f64] {
        &self.stiffness[..self.len]
    }

    /// Element slip forces \[N\].
    pub fn slip_force(&self) -> &[f64] {
        &self.slip_force[..self.len]
    }

    /// A model of `elements` elements whose virgin curve matches `dahl`'s (shape 1): the same
    /// initial stiffness `Σ k_i = sigma` and the same saturation force `Σ f_i = fc`.
    ///
    /// The virgin curve of Maxwell-slip is piecewise linear, with slope `Σ k_i` over the
    /// elements not yet slipping. It is built in force: `elements` segments, each adding
    /// `fc / elements` of force, the first with Dahl's initial slope `sigma` and segment
    /// `j >= 2` with Dahl's slope at the segment's middle force,
    /// `sigma (1 - (j - 1/2)/elements)`. Element `j` slips at the end of segment `j`; its
    /// stiffness is the drop in slope there. The largest force error against the Dahl virgin
    /// curve, over all displacements, is 3.5 % of fc for 8 elements and 1.0 % for 32 (measured by
    /// the test below; it falls roughly as 1/elements).
    pub fn matching(dahl: &Dahl, elements: usize) -> Result<Self> {
        positive("sigma", dahl.sigma, "N/m")?;
        if !(1..=MAX_ELEMENTS).contains(&elements) {
            return Err(NiasaError::Inconsistent {
                name: "elements",
                reason: format!("{elements} elements; between 1 and {MAX_ELEMENTS}"),
            });
        }
        let n = elements as f64;
        let slope = |j: usize| -> f64 {
            if j == 1 {
                dahl.sigma
            } else {
                dahl.sigma * (1.0 - (j as f64 - 0.5) / n)
            }
        };
        let mut ends = [0.0; MAX_ELEMENTS];
        let mut d = 0.0;
        for (j, end) in ends.iter_mut().enumerate().take(elements) {
            d += dahl.fc / n / slope(j + 1);
            *end = d;
        }
        let mut k = [0.0; MAX_ELEMENTS];
        let mut f = [0.0; MAX_ELEMENTS];
        for j in 0..elements {
            let next = if j + 1 < elements { slope(j + 2) } else { 0.0 };
            k[j] = slope(j + 1) - next;
            f[j] = k[j] * ends[j];
        }
        MaxwellSlip::new(&k[..elements], &f[..elements])
    }
}

impl FrictionModel for MaxwellSlip {
    type State = MaxwellSlipState;

    fn validate(&self) -> Result<()> {
        for (&k, &f) in self.stiffness().iter().zip(self.slip_force()) {
            positive("stiffness", k, "N/m")?;
            positive("slip_force", f, "N")?;
        }
        Ok(())
    }

    /// The virgin-curve state holding `f0` \[N\]: from no deflection, moved in the direction of
    /// `f0`'s sign until the elements hold `f0` (the stiffest-to-slip elements saturate first).
    fn state(&self, f0: f64) -> Result<MaxwellSlipState> {
        self.validate()?;
        let bound = self.force_bound();
        if !(f0.is_finite() && f0.abs() <= bound) {
            return Err(NiasaError::InvalidParameter {
                name: "f0",
                value: f0,
                unit: "N",
                reason: "initial friction must satisfy |f0| <= the sum of the slip forces",
            });
        }
        // niasa-control's virgin-curve state (its coefficients formed for it only): the
        // displacement d along the virgin curve with Σ k_i min(d, w_i) = |f0|.
        let st = MaxwellSlipParams::new(self.stiffness(), self.slip_force())?.state(f0)?;
        Ok(MaxwellSlipState {
            model: *self,
            deflection: st.deflection,
            s: st.s,
        })
    }

    fn force_bound(&self) -> f64 {
        self.slip_force().iter().sum()
    }

    /// Stiffnesses × `stiffness`, slip forces × `force`.
    fn scaled(&self, stiffness: f64, force: f64) -> Result<Self> {
        let k: Vec<f64> = self.stiffness().iter().map(|k| k * stiffness).collect();
        let f: Vec<f64> = self.slip_force().iter().map(|f| f * force).collect();
        MaxwellSlip::new(&k, &f)
    }
}

/// Running state of a Maxwell-slip model: the element deflections.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct MaxwellSlipState {
    model: MaxwellSlip,
    deflection: [f64; MAX_ELEMENTS],
    s: f64,
}

impl MaxwellSlipState {
    /// Deflection of element `i` \[m\].
    pub fn deflection(&self, i: usize) -> f64 {
        self.deflection[i]
    }
}

impl FrictionState for MaxwellSlipState {
    type Model = MaxwellSlip;

    #[inline(always)]
    fn advance(&mut self, dx: f64, _h: f64) {
        let m = &self.model;
        let w = m.slip_force().iter().zip(m.stiffness()).map(|(f, k)| f / k);
        step(&mut self.deflection[..m.len], &mut self.s, dx, w);
    }

    #[inline(always)]
    fn force(&self) -> f64 {
        force(self.model.stiffness(), &self.deflection)
    }

    /// `Σ k_i` over the elements that still deflect when moving on in the remembered direction.
    fn slope(&self) -> f64 {
        let m = &self.model;
        (0..m.len)
            .filter(|&i| self.s * self.deflection[i] < m.slip_force[i] / m.stiffness[i])
            .map(|i| m.stiffness[i])
            .sum()
    }

    /// Four lanes of models of one element count on the AVX2 path in one vector register,
    /// eight in two (`advance_avx2`): each lane the operations of the plant's general substep
    /// with [`FrictionState::advance`] and [`FrictionState::force`], in order, so its bits.
    /// Elsewhere (other counts, lanes of unequal element counts) the lanes run one by one.
    #[inline(always)]
    fn advance_fused_lanes<const LANES: usize>(
        plant: &Plant,
        st: &mut [&mut PlantState<Self>; LANES],
        i_cmd: [f64; LANES],
        f_noise: [f64; LANES],
        simd: Simd,
    ) -> bool {
        // The element counts are compared only where the AVX2 kernel could run.
        #[cfg(target_arch = "x86_64")]
        if simd == Simd::Avx2
            && st
                .iter()
                .all(|s| s.friction.model.len == st[0].friction.model.len)
        {
            avx2_lanes!(advance_avx2::<LANES>, simd, plant, st, i_cmd, f_noise);
        }
        let _ = (plant, st, i_cmd, f_noise, simd);
        false
    }

    /// The virgin-curve state of the same force (clipped) under the new model, with the
    /// remembered direction kept (the memory of earlier reversals is not carried over).
    fn reparametrised(&self, model: &MaxwellSlip) -> Self {
        if *model == self.model {
            return *self;
        }
        let bound = model.force_bound();
        let f = self.force().clamp(-bound, bound);
        match model.state(f) {
            Ok(mut st) => {
                st.s = self.s;
                st
            }
            Err(_) => *self,
        }
    }
}

/// [`FrictionState::advance_fused_lanes`] of `LANES = 4 G` Maxwell-slip lanes of one element
/// count, without a structural mode, with AVX2: the plant's general substep in registers
/// ([`Plant::advance_general_avx2`]) with [`SlipLanes`].
///
/// # Safety
/// The CPU must have AVX2.
#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2")]
unsafe fn advance_avx2<const G: usize, const LANES: usize>(
    p: &Plant,
    st: &mut [&mut PlantState<MaxwellSlipState>; LANES],
    i_cmd: [f64; LANES],
    f_noise: [f64; LANES],
) {
    use crate::simd::{each_lane, lanes_of};
    let n = st[0].friction.model.len;
    let zero = core::arch::x86_64::_mm256_setzero_pd();
    let mut fr = SlipLanes {
        n,
        k: [[zero; G]; MAX_ELEMENTS],
        w: [[zero; G]; MAX_ELEMENTS],
        d: [[zero; G]; MAX_ELEMENTS],
        s: lanes_of(|l| st[l].friction.s),
    };
    for e in 0..n {
        fr.k[e] = lanes_of(|l| st[l].friction.model.stiffness[e]);
        fr.w[e] = lanes_of(|l| {
            let m = &st[l].friction.model;
            m.slip_force[e] / m.stiffness[e]
        });
        fr.d[e] = lanes_of(|l| st[l].friction.deflection[e]);
    }
    // SAFETY: this function's CPU has AVX2.
    unsafe { p.advance_general_avx2(st, &mut fr, i_cmd, f_noise) };
    each_lane(&fr.s, |l, e| st[l].friction.s = e);
    for (e, de) in fr.d.iter().enumerate().take(n) {
        each_lane(de, |l, x| st[l].friction.deflection[e] = x);
    }
}

/// Maxwell-slip elements of `4 G` lanes of `n` elements each in AVX2 registers: stiffnesses
/// \[N/m\], deflection limits `f_i / k_i` \[m\] (formed once: the scalar step forms the same
/// quotient each substep), deflections \[m\], the remembered direction. [`step`] and
/// [`force`] on each lane with the same IEEE operations in the same order (the clamp as
/// `f64::clamp`, the direction's test as a blend, the force summed in element order from
/// `-0.0` as `f64`'s `Sum`).
#[cfg(target_arch = "x86_64")]
struct SlipLanes<const G: usize> {
    n: usize,
    k: [[core::arch::x86_64::__m256d; G]; MAX_ELEMENTS],
    w: [[core::arch::x86_64::__m256d; G]; MAX_ELEMENTS],
    d: [[core::arch::x86_64::__m256d; G]; MAX_ELEMENTS],
    s: [core::arch::x86_64::__m256d; G],
}

#[cfg(target_arch = "x86_64")]
impl<const G: usize> crate::plant::FrictionLanes<G> for SlipLanes<G> {
    #[inline(always)]
    unsafe fn force(&self, g: usize) -> core::arch::x86_64::__m256d {
        use core::arch::x86_64::*;
        let mut f = _mm256_set1_pd(-0.0);
        for e in 0..self.n {
            f = _mm256_add_pd(f, _mm256_mul_pd(self.k[e][g], self.d[e][g]));
        }
        f
    }

    /// The direction of a displacement that is not zero (NaN included), then each element.
    #[inline(always)]
    unsafe fn advance(&mut self, g: usize, dx: core::arch::x86_64::__m256d) {
        use core::arch::x86_64::*;
        let (zero, sign) = (_mm256_setzero_pd(), _mm256_set1_pd(-0.0));
        let moved = _mm256_cmp_pd::<_CMP_NEQ_UQ>(dx, zero);
        let back = _mm256_cmp_pd::<_CMP_LT_OQ>(dx, zero);
        let s_new = _mm256_blendv_pd(_mm256_set1_pd(1.0), _mm256_set1_pd(-1.0), back);
        self.s[g] = _mm256_blendv_pd(self.s[g], s_new, moved);
        for e in 0..self.n {
            let w = self.w[e][g];
            let d = _mm256_add_pd(self.d[e][g], dx);
            // SAFETY: the caller's CPU has AVX2.
            self.d[e][g] = unsafe { crate::simd::clamp(d, _mm256_xor_pd(w, sign), w) };
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Fails if an AVX2 lane of the plant with Maxwell-slip friction differs in any bit from
    /// the scalar plant (the portable path, lane by lane): 2,000 periods of eight lanes in one
    /// call (two registers) and of four, random commands and disturbances, each lane its own
    /// model of eight elements (the default Dahl's match, a stiffer and weaker one, one with
    /// uneven elements), one lane that never moves with its remembered direction negative;
    /// and lanes of unequal element counts (the scalar lanes). Catches e.g. a force summed in
    /// another order, the direction set by a zero displacement, a limit formed by a
    /// reciprocal, or a clamp that is not `f64::clamp`.
    #[test]
    fn avx2_lanes_equal_portable_lanes_bit_for_bit() {
        use crate::plant::PlantState;
        use crate::simd::Simd;
        if !Simd::Avx2.available() {
            return;
        }
        let dahl = Dahl::new(8.66e6, 0.64, 1.0).unwrap();
        let uneven: Vec<f64> = (1..=8).map(|e| 1e6 * (e * e) as f64).collect();
        let slips: Vec<f64> = (1..=8).map(|e| 0.02 * (9 - e) as f64).collect();
        let models = [
            MaxwellSlip::matching(&dahl, 8).unwrap(),
            MaxwellSlip::matching(&Dahl::new(3e7, 0.2, 1.0).unwrap(), 8).unwrap(),
            MaxwellSlip::new(&uneven, &slips).unwrap(),
            MaxwellSlip::matching(&Dahl::new(3e6, 1.2, 1.0).unwrap(), 8).unwrap(),
        ];
        let start = |l: usize, models: &[MaxwellSlip]| {
            let m = models[l % models.len()];
            let f0 = if l == 7 {
                0.0
            } else {
                (0.3 - 0.1 * l as f64) * m.force_bound()
            };
            let mut friction = m.state(f0).unwrap();
            if l == 7 {
                friction.s = -1.0;
            }
            PlantState {
                x: 1e-3 * l as f64,
                v: 0.0,
                deflection: 0.0,
                deflection_rate: 0.0,
                current: 0.0,
                friction,
            }
        };
        let unequal = [models[0], MaxwellSlip::matching(&dahl, 5).unwrap()];
        let mut flips = 0;
        for (lanes, models) in [(8usize, &models[..]), (4, &models[..]), (8, &unequal[..])] {
            let start: Vec<PlantState<MaxwellSlipState>> =
                (0..lanes).map(|l| start(l, models)).collect();
            let (end, f) = crate::plant::avx2_against_portable(
                &start,
                2_000,
                11,
                (7, 0.0, 0.0),
                |s| {
                    let mut b = vec![s.x, s.v, s.current, s.friction.s];
                    b.extend_from_slice(&s.friction.deflection);
                    b.into_iter().map(f64::to_bits).collect()
                },
                |s| s.friction.s,
            );
            flips += f;
            if lanes == 8 {
                assert!(end[7].v == 0.0 && end[7].friction.s == -1.0);
            }
        }
        assert!(flips > 100, "only {flips} reversals");
    }

    fn path_force(m: &MaxwellSlip, path: &[f64]) -> Vec<f64> {
        m.force_along_path(path, &[], 0.0).unwrap()
    }

    #[test]
    fn closing_an_inner_loop_returns_the_force_to_its_start() {
        let m = MaxwellSlip::matching(&Dahl::new(8.66e6, 0.64, 1.0).unwrap(), 8).unwrap();
        // 0 → 200 nm → 120 nm (inner reversal) → 200 nm (closes the loop) → 250 nm.
        let mut path = vec![];
        for (a, b) in [
            (0.0, 200e-9),
            (200e-9, 120e-9),
            (120e-9, 200e-9),
            (200e-9, 250e-9),
        ] {
            for k in 0..100 {
                path.push(a + (b - a) * k as f64 / 100.0);
            }
        }
        path.push(250e-9);
        let f = path_force(&m, &path);
        // Force at 200 nm before the inner loop (sample 100) and after closing it (sample 300).
        assert!((f[100] - f[300]).abs() < 1e-12, "{} vs {}", f[100], f[300]);
        // Moving on continues the virgin curve as if the loop had not happened.
        let direct = path_force(&m, &[0.0, 250e-9]);
        assert!((f[f.len() - 1] - direct[1]).abs() < 1e-12);
        // Dahl has no such memory: after the same inner loop its force at 200 nm differs.
        let dahl = Dahl::new(8.66e6, 0.64, 1.0).unwrap();
        let fd = dahl.force_along_path(&path, &[], 0.0).unwrap();
        assert!((fd[100] - fd[300]).abs() > 1e-3);
    }

    #[test]
    fn matching_keeps_stiffness_and_saturation_and_bounds_the_curve_error() {
        let dahl = Dahl::new(8.66e6, 0.64, 1.0).unwrap();
        for (elements, bound) in [(8, 0.035), (32, 0.010)] {
            let m = MaxwellSlip::matching(&dahl, elements).unwrap();
            let k: f64 = m.stiffness().iter().sum();
            assert!((k - dahl.sigma).abs() < 1e-6 * dahl.sigma);
            assert!((m.force_bound() - dahl.fc).abs() < 1e-12);
            let path: Vec<f64> = (0..=4000).map(|j| j as f64 * 0.25e-9).collect();
            let a = path_force(&m, &path);
            let b = dahl.force_along_path(&path, &[], 0.0).unwrap();
            let worst = a
                .iter()
                .zip(&b)
                .map(|(x, y)| (x - y).abs())
                .fold(0.0, f64::max);
            assert!(worst <= bound * dahl.fc, "{elements}: {}", worst / dahl.fc);
            assert!(
                worst > 0.2 * bound * dahl.fc,
                "{elements}: the stated error is tight"
            );
        }
    }

    #[test]
    fn virgin_state_holds_the_force_and_slopes_add_up() {
        let m = MaxwellSlip::matching(&Dahl::new(8.66e6, 0.64, 1.0).unwrap(), 8).unwrap();
        for f0 in [0.0, 0.2, -0.5, 0.64] {
            let st = m.state(f0).unwrap();
            assert!((st.force() - f0).abs() < 1e-12, "{f0}: {}", st.force());
        }
        assert_eq!(
            m.state(0.0).unwrap().slope(),
            m.stiffness().iter().sum::<f64>()
        );
        assert_eq!(m.state(0.64).unwrap().slope(), 0.0);
        assert!(m.state(0.7).is_err());
        assert!(MaxwellSlip::new(&[1.0], &[1.0, 2.0]).is_err());
        assert!(MaxwellSlip::new(&[1.0, -1.0], &[1.0, 2.0]).is_err());
    }
}

/// The elements as the Python layer lists them, for (de)serialisation through
/// [`MaxwellSlip::new`].
#[cfg(feature = "serde")]
#[derive(serde::Deserialize, serde::Serialize)]
struct Elements {
    stiffness: Vec<f64>,
    slip_force: Vec<f64>,
}

#[cfg(feature = "serde")]
impl TryFrom<Elements> for MaxwellSlip {
    type Error = NiasaError;

    fn try_from(e: Elements) -> Result<Self> {
        MaxwellSlip::new(&e.stiffness, &e.slip_force)
    }
}

#[cfg(feature = "serde")]
impl From<MaxwellSlip> for Elements {
    fn from(m: MaxwellSlip) -> Self {
        Elements {
            stiffness: m.stiffness().to_vec(),
            slip_force: m.slip_force().to_vec(),
        }
    }
}
