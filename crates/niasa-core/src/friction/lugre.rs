//! LuGre friction (Canudas de Wit, Olsson, Åström and Lischinsky, IEEE TAC 40(3), 1995).
//!
//! `dz/dt = v - sigma0 |v| z / g(v)`, `g(v) = fc + (fs - fc) exp(-(v/vs)^2)`,
//! `F = sigma0 z + sigma1 dz/dt + sigma2 v`.
//!
//! **Scheme.** While sliding, the z-equation is stiff (rate `sigma0 |v| / g(v)`, ~1e6 1/s at
//! 0.1 m/s) but, for a velocity `v = dx/h` held over a substep of length `h`, it is linear in
//! z, so each substep is integrated exactly: with `a h = sigma0 |dx| / g(v)` and the sliding
//! value `z_ss = sgn(v) g(v) / sigma0`, `z(h) = z_ss + (z(0) - z_ss) exp(-a h)`. The
//! micro-damping uses the substep's mean rate `(z(h) - z(0)) / h`, so that the impulse it gives
//! the mass over the substep is exactly `sigma1 Δz` (the instantaneous `dz/dt` at the end of a
//! stiff substep would lose it). In pre-rolling `Δz ≈ dx`, so `sigma1` acts on the mass as a
//! damper of the substep's velocity; the plant's kick then sees a damping rate of at most
//! `2 sigma1 / m` (the factor 2 right after a reversal), which the velocity-Verlet kick survives
//! while `2 sigma1 h / m < 2`: at `sigma1 = sqrt(sigma0 m)` ≈ 4,000 N·s/m, 1.8 kg and 4 substeps
//! at 8 kHz the product is 0.14. Convergence in substeps and the comparison with scipy's Radau
//! on a driven mass in closed loop are in the Python tests (`tests/test_lugre.py`).
//!
//! The arithmetic (the check, the Stribeck curve and `advance`) is niasa-control's
//! (`lugre.rs`, generic over the float, run here in f64): one source for the plant's friction
//! and the drive's feedforward.

use super::{FrictionModel, FrictionState};
use crate::error::{NiasaError, Result};
use crate::plant::{Plant, PlantState};
use crate::simd::Simd;
use niasa_control::{LuGreModel, LuGreParams};

/// Parameters of the LuGre model (SI units).
#[derive(Debug, Clone, Copy, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Deserialize, serde::Serialize))]
pub struct LuGre {
    /// Bristle stiffness `sigma0` \[N/m\] (the pre-rolling stiffness, like Dahl's sigma).
    pub sigma0: f64,
    /// Micro-damping `sigma1` \[N·s/m\].
    pub sigma1: f64,
    /// Viscous friction `sigma2` \[N·s/m\].
    pub sigma2: f64,
    /// Coulomb level `fc` \[N\].
    pub fc: f64,
    /// Stiction (breakaway) level `fs` \[N\], `fs >= fc`.
    pub fs: f64,
    /// Stribeck velocity `vs` \[m/s\].
    pub vs: f64,
}

impl LuGre {
    /// Builds and validates a LuGre model.
    pub fn new(sigma0: f64, sigma1: f64, sigma2: f64, fc: f64, fs: f64, vs: f64) -> Result<Self> {
        let m = Self {
            sigma0,
            sigma1,
            sigma2,
            fc,
            fs,
            vs,
        };
        m.validate()?;
        Ok(m)
    }

    /// `g(v)` \[N\]: the steady sliding friction at velocity `v` \[m/s\], Stribeck curve
    /// (niasa-control's `g`, which does not read the period).
    #[inline(always)]
    pub fn g(&self, v: f64) -> f64 {
        self.params(1.0).g(v)
    }

    /// The model as niasa-control's (the same numbers).
    #[inline(always)]
    pub(super) fn control(&self) -> LuGreModel {
        LuGreModel {
            sigma0: self.sigma0,
            sigma1: self.sigma1,
            sigma2: self.sigma2,
            fc: self.fc,
            fs: self.fs,
            vs: self.vs,
        }
    }

    /// niasa-control's f64 coefficients of the model held over a substep of `h` \[s\] (the
    /// same numbers, unchecked: the model is valid and `h` > 0 comes from the plant).
    #[inline(always)]
    pub(super) fn params(&self, h: f64) -> LuGreParams<f64> {
        self.control().params(h)
    }
}

impl FrictionModel for LuGre {
    type State = LuGreState;

    /// niasa-control's check ([`LuGreModel::validate`]).
    fn validate(&self) -> Result<()> {
        Ok(self.control().validate()?)
    }

    /// A state at rest with `z = f0 / sigma0` (the bristles hold `f0`), remembered direction
    /// the sign of `f0`.
    fn state(&self, f0: f64) -> Result<LuGreState> {
        self.validate()?;
        check_f0(f0, self.fs)?;
        Ok(LuGreState {
            model: *self,
            st: self.params(1.0).state(f0)?,
        })
    }

    fn force_bound(&self) -> f64 {
        self.fs
    }

    /// `sigma0 × stiffness` and `sigma1 × sqrt(stiffness)` (the bristles' damping ratio
    /// `sigma1 / (2 sqrt(sigma0 m))` is kept), `fc, fs × force`; `sigma2` and `vs` kept.
    fn scaled(&self, stiffness: f64, force: f64) -> Result<Self> {
        LuGre::new(
            self.sigma0 * stiffness,
            self.sigma1 * stiffness.max(0.0).sqrt(),
            self.sigma2,
            self.fc * force,
            self.fs * force,
            self.vs,
        )
    }
}

/// Checks a start friction `f0` \[N\] against the stiction level `fs` \[N\] (LuGre's and the
/// elastoplastic model's).
pub(super) fn check_f0(f0: f64, fs: f64) -> Result<()> {
    if f0.is_finite() && f0.abs() <= fs {
        Ok(())
    } else {
        Err(NiasaError::InvalidParameter {
            name: "f0",
            value: f0,
            unit: "N",
            reason: "initial friction must satisfy |f0| <= fs",
        })
    }
}

/// Running state of a LuGre model.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct LuGreState {
    model: LuGre,
    /// niasa-control's state: bristle deflection z \[m\], friction force over the last substep
    /// \[N\], remembered direction of motion ±1.
    st: niasa_control::LuGreState<f64>,
}

impl LuGreState {
    /// Bristle deflection z \[m\].
    pub fn z(&self) -> f64 {
        self.st.z
    }
}

impl FrictionState for LuGreState {
    type Model = LuGre;

    #[inline(always)]
    fn advance(&mut self, dx: f64, h: f64) {
        self.model.params(h).advance(&mut self.st, dx);
    }

    #[inline(always)]
    fn force(&self) -> f64 {
        self.st.force
    }

    /// `sigma0 (1 - s sigma0 z / fs)` for slow motion in the remembered direction `s`.
    #[inline(always)]
    fn slope(&self) -> f64 {
        let m = &self.model;
        m.sigma0 * (1.0 - self.st.s * m.sigma0 * self.st.z / m.fs).max(0.0)
    }

    /// Four lanes on the AVX2 path in one vector register, eight in two (`advance_avx2`): each
    /// lane the operations of the plant's general substep with [`FrictionState::advance`], in
    /// order, so its bits. Elsewhere (and for other counts) the lanes run one by one.
    #[inline(always)]
    fn advance_fused_lanes<const LANES: usize>(
        plant: &Plant,
        st: &mut [&mut PlantState<Self>; LANES],
        i_cmd: [f64; LANES],
        f_noise: [f64; LANES],
        simd: Simd,
    ) -> bool {
        avx2_lanes!(advance_avx2::<LANES>, simd, plant, st, i_cmd, f_noise);
        let _ = (plant, st, i_cmd, f_noise, simd);
        false
    }

    fn reparametrised(&self, model: &LuGre) -> Self {
        if *model == self.model {
            return *self;
        }
        let f = (self.model.sigma0 * self.st.z).clamp(-model.fs, model.fs);
        Self {
            model: *model,
            st: niasa_control::LuGreState {
                z: f / model.sigma0,
                force: f,
                s: self.st.s,
            },
        }
    }
}

/// [`FrictionState::advance_fused_lanes`] of `LANES = 4 G` LuGre lanes without a structural
/// mode with AVX2: the plant's general substep in registers ([`Plant::advance_general_avx2`])
/// with [`LuGreLanes`].
///
/// # Safety
/// The CPU must have AVX2.
#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2")]
unsafe fn advance_avx2<const G: usize, const LANES: usize>(
    p: &Plant,
    st: &mut [&mut PlantState<LuGreState>; LANES],
    i_cmd: [f64; LANES],
    f_noise: [f64; LANES],
) {
    use crate::simd::{each_lane, lanes_of};
    let model = |f: fn(&LuGre) -> f64| lanes_of::<G>(|l| f(&st[l].friction.model));
    let mut fr = LuGreLanes {
        sigma0: model(|m| m.sigma0),
        sigma1: model(|m| m.sigma1),
        sigma2: model(|m| m.sigma2),
        fc: model(|m| m.fc),
        fs: model(|m| m.fs),
        vs: model(|m| m.vs),
        h: core::arch::x86_64::_mm256_set1_pd(p.h),
        z: lanes_of(|l| st[l].friction.st.z),
        force: lanes_of(|l| st[l].friction.st.force),
        s: lanes_of(|l| st[l].friction.st.s),
    };
    // SAFETY: this function's CPU has AVX2.
    unsafe { p.advance_general_avx2(st, &mut fr, i_cmd, f_noise) };
    each_lane(&fr.z, |l, e| st[l].friction.st.z = e);
    each_lane(&fr.force, |l, e| st[l].friction.st.force = e);
    each_lane(&fr.s, |l, e| st[l].friction.st.s = e);
}

/// LuGre's parameters and state of `4 G` lanes in AVX2 registers, and the plant's substep `h`
/// \[s\]: [`LuGreParams::advance`] on each lane with the same IEEE operations in the same
/// order (the displacement's zero and sign tests as blends; the exponentials
/// [`crate::exp::exp_avx2`], the scalar one's bits).
#[cfg(target_arch = "x86_64")]
struct LuGreLanes<const G: usize> {
    sigma0: [core::arch::x86_64::__m256d; G],
    sigma1: [core::arch::x86_64::__m256d; G],
    sigma2: [core::arch::x86_64::__m256d; G],
    fc: [core::arch::x86_64::__m256d; G],
    fs: [core::arch::x86_64::__m256d; G],
    vs: [core::arch::x86_64::__m256d; G],
    h: core::arch::x86_64::__m256d,
    z: [core::arch::x86_64::__m256d; G],
    force: [core::arch::x86_64::__m256d; G],
    s: [core::arch::x86_64::__m256d; G],
}

#[cfg(target_arch = "x86_64")]
impl<const G: usize> crate::plant::FrictionLanes<G> for LuGreLanes<G> {
    #[inline(always)]
    unsafe fn force(&self, g: usize) -> core::arch::x86_64::__m256d {
        self.force[g]
    }

    /// A lane that did not move keeps `z` and its direction, its force `sigma0 z`.
    #[inline(always)]
    unsafe fn advance(&mut self, g: usize, dx: core::arch::x86_64::__m256d) {
        use crate::exp::exp_avx2;
        use core::arch::x86_64::*;
        let all = _mm256_set1_pd;
        let (add, sub, mul, div) = (_mm256_add_pd, _mm256_sub_pd, _mm256_mul_pd, _mm256_div_pd);
        let (sign, zero, h) = (all(-0.0), _mm256_setzero_pd(), self.h);
        let (sigma0, fc) = (self.sigma0[g], self.fc[g]);
        let still = _mm256_cmp_pd::<_CMP_EQ_OQ>(dx, zero);
        let vel = div(dx, h);
        let back = _mm256_cmp_pd::<_CMP_LT_OQ>(dx, zero);
        let s_new = _mm256_blendv_pd(all(1.0), all(-1.0), back);
        let r = div(vel, self.vs[g]);
        // SAFETY: the caller's CPU has AVX2.
        let stribeck = unsafe { exp_avx2(mul(_mm256_xor_pd(r, sign), r)) };
        let gv = add(fc, mul(sub(self.fs[g], fc), stribeck));
        let z_ss = div(mul(s_new, gv), sigma0);
        let z0 = self.z[g];
        let arg = div(
            mul(_mm256_xor_pd(sigma0, sign), _mm256_andnot_pd(sign, dx)),
            gv,
        );
        // SAFETY: the caller's CPU has AVX2.
        let decay = unsafe { exp_avx2(arg) };
        let z_new = add(z_ss, mul(sub(z0, z_ss), decay));
        let f_new = add(
            add(
                mul(sigma0, z_new),
                div(mul(self.sigma1[g], sub(z_new, z0)), h),
            ),
            mul(self.sigma2[g], vel),
        );
        self.z[g] = _mm256_blendv_pd(z_new, z0, still);
        self.s[g] = _mm256_blendv_pd(s_new, self.s[g], still);
        self.force[g] = _mm256_blendv_pd(f_new, mul(sigma0, z0), still);
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn model() -> LuGre {
        LuGre::new(8.66e6, 1000.0, 0.0, 0.64, 0.8, 1e-3).unwrap()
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
        let mut back = st;
        for _ in 0..200 {
            back.advance(-v * h, h);
        }
        assert!((back.force() + m.g(v)).abs() < 1e-9);
    }

    #[test]
    fn exact_z_update_matches_a_fine_rk4() {
        let m = model();
        let (v, h) = (2e-4, 1.0 / 32000.0);
        let mut st = m.state(0.1).unwrap();
        st.advance(v * h, h);
        // RK4 of dz/dt = v - sigma0 |v| z / g(v) over h in 10,000 steps.
        let f = |z: f64| v - m.sigma0 * v.abs() * z / m.g(v);
        let (mut z, n) = (0.1 / m.sigma0, 10_000);
        let dt = h / n as f64;
        for _ in 0..n {
            let k1 = f(z);
            let k2 = f(z + 0.5 * dt * k1);
            let k3 = f(z + 0.5 * dt * k2);
            let k4 = f(z + dt * k3);
            z += dt / 6.0 * (k1 + 2.0 * k2 + 2.0 * k3 + k4);
        }
        assert!(
            (st.z() - z).abs() <= 1e-12 * z.abs().max(1e-12),
            "{} vs {z}",
            st.z()
        );
    }

    /// Fails if an AVX2 lane of the plant with LuGre friction differs in any bit from the
    /// scalar plant (the portable path, lane by lane): 4,000 periods of eight lanes in one call
    /// (two registers) and of four, random commands and disturbances, each lane its own model
    /// — one with viscous friction, one whose Stribeck velocity is so small that sliding sends
    /// the exponential to its far path, a stiff one — and one lane that never moves (the
    /// zero-displacement rule: its force `sigma0 z`, its direction kept), reversals included.
    /// Catches e.g. a reordered sum (no FMA), a missing blend of the still lane, or a quotient
    /// formed by a reciprocal.
    #[test]
    fn avx2_lanes_equal_portable_lanes_bit_for_bit() {
        use crate::plant::PlantState;
        use crate::simd::Simd;
        if !Simd::Avx2.available() {
            return;
        }
        let models = [
            model(),
            LuGre::new(8.66e6, 3948.0, 12.0, 0.64, 0.96, 1e-3).unwrap(),
            LuGre::new(4e6, 500.0, 0.0, 0.3, 0.5, 1e-6).unwrap(),
            LuGre::new(3e7, 8000.0, 1.0, 1.2, 1.5, 5e-3).unwrap(),
        ];
        // Lane 7 holds a deflection against a disturbance equal to its force (so its
        // acceleration is exactly 0) with its remembered direction negative.
        let (z7, s7) = (1e-8, -1.0);
        let f7 = models[3].sigma0 * z7;
        let start = |l: usize| {
            let m = models[l % 4];
            let mut friction = m.state((0.3 - 0.1 * l as f64) * m.fc).unwrap();
            if l == 7 {
                friction.st = niasa_control::LuGreState {
                    z: z7,
                    force: f7,
                    s: s7,
                };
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
        let mut flips = 0;
        for lanes in [8usize, 4] {
            let start: Vec<PlantState<LuGreState>> = (0..lanes).map(start).collect();
            let (end, f) = crate::plant::avx2_against_portable(
                &start,
                4_000,
                9 + lanes as u64,
                (7, 0.0, f7),
                |s| {
                    let st = s.friction.st;
                    [s.x, s.v, s.current, st.z, st.force, st.s]
                        .map(f64::to_bits)
                        .to_vec()
                },
                |s| s.friction.st.s,
            );
            flips += f;
            if lanes == 8 {
                let still = end[7].friction.st;
                assert!(end[7].v == 0.0 && (still.z, still.force, still.s) == (z7, f7, s7));
            }
        }
        assert!(flips > 100, "only {flips} reversals");
    }

    #[test]
    fn rejects_bad_parameters_with_names() {
        let e = LuGre::new(8.66e6, 0.0, 0.0, 0.64, 0.5, 1e-3).unwrap_err();
        assert!(e.to_string().contains("fs"), "{e}");
        assert!(LuGre::new(-1.0, 0.0, 0.0, 0.64, 0.8, 1e-3).is_err());
        assert!(LuGre::new(1.0, 0.0, 0.0, 0.64, 0.8, 0.0).is_err());
        assert!(model().state(0.9).is_err());
    }
}
