//! Dahl friction (paper eq. 3), integrated exactly over displacement.
//!
//! The model is `dF/dx = sigma * (1 - F/fc * sgn(dx))^i`. Along a monotone displacement of length
//! `d >= 0` in direction `s = ±1`, write `y = 1 - s*F/fc` (0 at saturation in the direction of
//! motion, 2 at saturation against it). Then `dy/dd = -(sigma/fc) * y^i`, whose exact solution is
//!
//! * `i = 1`: `y(d) = y0 * exp(-sigma*d/fc)`;
//! * `i != 1`: `y(d)^(1-i) = y0^(1-i) + (i-1)*sigma*d/fc` (for `i < 1` the state reaches `y = 0`,
//!   Coulomb saturation, at finite distance and stays there).
//!
//! A reversal maps `y -> 2 - y` (same force, opposite direction). The state is therefore kept as
//! `(s, y)` and the force is `F = s*fc*(1-y)`, which makes `|F| <= fc` hold by construction and
//! costs no division in the update. Explicit time stepping would need steps far below 1 µs:
//! at 0.1 m/s the friction rate `sigma*v` is about 1e6 N/s.

use super::{FrictionModel, FrictionState};
use crate::error::{non_negative, positive, NiasaError, Result};
use crate::exp::exp;
use crate::plant::{Plant, PlantState};
use crate::simd::Simd;

/// Parameters of the Dahl model.
#[derive(Debug, Clone, Copy, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Deserialize, serde::Serialize))]
pub struct Dahl {
    /// Initial contact (pre-rolling) stiffness `sigma` \[N/m\].
    pub sigma: f64,
    /// Coulomb friction level `fc` \[N\].
    pub fc: f64,
    /// Shape factor `i` \[-\] (1 is the classical Dahl model).
    pub shape: f64,
}

impl Dahl {
    /// Builds and validates a Dahl model. `sigma` may be zero (no friction model, used by NIASA
    /// to fall back to its base PID); `fc` and `shape` must be positive.
    pub fn new(sigma: f64, fc: f64, shape: f64) -> Result<Self> {
        Self::check(("sigma", sigma), ("fc", fc), shape)?;
        Ok(Self { sigma, fc, shape })
    }

    /// The checks of [`Dahl::new`], with the stiffness and the Coulomb level named as the
    /// caller's public API names them (NIASA's model calls them `sigma_hat`, `fc_hat`).
    pub fn check(
        (sigma_name, sigma): (&'static str, f64),
        (fc_name, fc): (&'static str, f64),
        shape: f64,
    ) -> Result<()> {
        non_negative(sigma_name, sigma, "N/m")?;
        positive(fc_name, fc, "N")?;
        positive("shape", shape, "")?;
        Ok(())
    }

    /// [`FrictionModel::state`], with the initial force named `name` in its error.
    pub fn state_named(&self, name: &'static str, f0: f64) -> Result<DahlState> {
        if !(f0.is_finite() && f0.abs() <= self.fc) {
            return Err(NiasaError::InvalidParameter {
                name,
                value: f0,
                unit: "N",
                reason: "initial friction must satisfy |f0| <= fc",
            });
        }
        Ok(DahlState::from_force(*self, f0))
    }
}

impl FrictionModel for Dahl {
    type State = DahlState;

    fn validate(&self) -> Result<()> {
        Dahl::new(self.sigma, self.fc, self.shape).map(|_| ())
    }

    /// A state holding force `f0` \[N\]; its remembered direction is the sign of `f0`
    /// (the state reads as if `f0` had been reached by moving that way).
    fn state(&self, f0: f64) -> Result<DahlState> {
        self.state_named("f0", f0)
    }

    fn force_bound(&self) -> f64 {
        self.fc
    }

    /// `sigma × stiffness`, `fc × force`; the shape is kept.
    fn scaled(&self, stiffness: f64, force: f64) -> Result<Self> {
        Dahl::new(self.sigma * stiffness, self.fc * force, self.shape)
    }
}

/// Least-squares cost of the Dahl model against a measured friction record, for many parameter
/// sets at once (the population of a global search).
///
/// Each row of `params` is `[sigma, fc, shape, r0]`: the model starts from force `r0 * fc` at
/// `path[0]` (`|r0| <= 1`) and is driven along `path` \[m\]. With `F` the model force, the
/// residual is `target - F - b` where the constant `b` (an amplifier bias, \[N\]) takes its
/// least-squares value `mean(target - F)`. Returns `(sse [N²], b [N])` per row.
pub fn fit_costs(path: &[f64], target: &[f64], params: &[[f64; 4]]) -> Result<Vec<(f64, f64)>> {
    if path.len() != target.len() || path.is_empty() {
        return Err(NiasaError::Inconsistent {
            name: "target",
            reason: format!(
                "{} target samples for {} path samples (need equal, non-zero lengths)",
                target.len(),
                path.len()
            ),
        });
    }
    if let Some(k) = target.iter().position(|v| !v.is_finite()) {
        return Err(NiasaError::Inconsistent {
            name: "target",
            reason: format!("target[{k}] = {} N is not finite", target[k]),
        });
    }
    let n = path.len() as f64;
    let mut residual = vec![0.0; path.len()];
    params
        .iter()
        .map(|&[sigma, fc, shape, r0]| {
            let model = Dahl::new(sigma, fc, shape)?;
            let mut state = model.state(r0 * fc)?;
            let mut prev = path[0];
            let mut sum = 0.0;
            for ((r, &p), &y) in residual.iter_mut().zip(path).zip(target) {
                if !p.is_finite() {
                    return Err(NiasaError::Inconsistent {
                        name: "path",
                        reason: format!("path contains {p} m, not finite"),
                    });
                }
                state.move_by(p - prev);
                prev = p;
                *r = y - state.force();
                sum += *r;
            }
            let bias = sum / n;
            let sse = residual.iter().map(|r| (r - bias) * (r - bias)).sum();
            Ok((sse, bias))
        })
        .collect()
}

/// Exact-update state of a Dahl model, with its precomputed constants.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct DahlState {
    /// Remembered direction of motion, ±1.
    pub(crate) s: f64,
    /// `1 - s*F/fc`, in `[0, 2]`.
    pub(crate) y: f64,
    /// `sigma / fc` \[1/m\].
    pub(crate) rate: f64,
    sigma: f64,
    pub(crate) fc: f64,
    shape: f64,
    /// Whether `shape == 1` (the exponential closed form).
    pub(crate) unit_shape: bool,
}

impl DahlState {
    fn from_force(p: Dahl, f0: f64) -> Self {
        let s = if f0 < 0.0 { -1.0 } else { 1.0 };
        Self {
            s,
            y: 1.0 - s * f0 / p.fc,
            rate: p.sigma / p.fc,
            sigma: p.sigma,
            fc: p.fc,
            shape: p.shape,
            unit_shape: p.shape == 1.0,
        }
    }

    /// The state of force `force` \[N\] with remembered direction `direction` (its sign; 0 reads
    /// as the slope at y = 1 − 0 = 1), as a slope lookup: `y = clamp(1 − s F/fc, 0, 2)`.
    pub fn at(p: Dahl, force: f64, direction: f64) -> Self {
        let s = if direction > 0.0 {
            1.0
        } else if direction < 0.0 {
            -1.0
        } else {
            0.0
        };
        let mut st = Self::from_force(p, force);
        st.s = s;
        st.y = (1.0 - s * force / p.fc).clamp(0.0, 2.0);
        st
    }

    /// The same force (clipped to ±`p.fc`) and remembered direction under new parameters `p`.
    /// Unchanged parameters leave the state bit for bit as it is.
    pub fn reparametrised(&self, p: Dahl) -> Self {
        if (p.sigma, p.fc, p.shape) == (self.sigma, self.fc, self.shape) {
            return *self;
        }
        let f = self.force().clamp(-p.fc, p.fc);
        let mut st = Self::from_force(p, f);
        st.s = self.s;
        st.y = (1.0 - self.s * f / p.fc).clamp(0.0, 2.0);
        st
    }

    /// Moves the state along a displacement `dx` \[m\]. `dx == 0` keeps the remembered direction.
    #[inline(always)]
    pub fn move_by(&mut self, dx: f64) {
        if dx * self.s < 0.0 {
            self.s = -self.s;
            self.y = 2.0 - self.y;
        }
        let d = dx.abs();
        if self.rate == 0.0 {
            // A zero-stiffness state (a plain PID's model): exp(-0·d) = 1, nothing moves.
        } else if self.unit_shape {
            self.y *= exp(-self.rate * d);
        } else {
            self.y = shaped_relax(self.y, self.shape, self.rate * d);
        }
    }

    /// Friction force \[N\].
    #[inline(always)]
    pub fn force(&self) -> f64 {
        self.s * self.fc * (1.0 - self.y)
    }

    /// Local slope `dF/dx` \[N/m\] for continued motion in the remembered direction.
    #[inline(always)]
    pub fn slope(&self) -> f64 {
        if self.unit_shape {
            self.sigma * self.y
        } else {
            self.sigma * libm::pow(self.y, self.shape)
        }
    }

    /// Remembered direction of motion, ±1.
    pub fn direction(&self) -> f64 {
        self.s
    }
}

impl FrictionState for DahlState {
    type Model = Dahl;

    #[inline(always)]
    fn advance(&mut self, dx: f64, _h: f64) {
        self.move_by(dx);
    }

    #[inline(always)]
    fn force(&self) -> f64 {
        DahlState::force(self)
    }

    #[inline(always)]
    fn slope(&self) -> f64 {
        DahlState::slope(self)
    }

    fn reparametrised(&self, model: &Dahl) -> Self {
        DahlState::reparametrised(self, *model)
    }

    /// Shape 1, the hot path: the plant's scheme, arranged so that the chain from one velocity
    /// to the next holds only the exponential and four multiply-adds. With `F = s·fc·(1-y)`,
    /// `v += k·(a_lin - F/m - c·v/m)` is `v·(1 - k·c/m) + k·a_lin - k·s·fc/m + (k·s·fc/m)·y`.
    #[inline(always)]
    fn advance_fused(plant: &Plant, st: &mut PlantState<Self>, i_cmd: f64, f_noise: f64) -> bool {
        if !st.friction.unit_shape {
            return false;
        }
        let p = plant;
        let a_ext = p.bias_m + f_noise * p.inv_m;
        let (mut x, mut v, mut i) = (st.x, st.v, st.current);
        let fr = &mut st.friction;
        let (mut s, mut y) = (fr.s, fr.y);
        let fc_m = fr.fc * p.inv_m;
        let neg_rate_h = -fr.rate * p.h;
        let kick_step = |v: f64, i: f64, s: f64, y: f64, k: f64| {
            let ks = k * fc_m * s;
            v * (1.0 - k * p.c_m) + k * (a_ext + p.kf_m * i) - ks + ks * y
        };
        v = kick_step(v, i, s, y, p.half_h);
        for j in 0..p.substeps {
            x += p.h * v;
            // Reversal: same force, opposite direction (see `DahlState::advance`).
            let flip = v * s < 0.0;
            s = if flip { -s } else { s };
            y = if flip { 2.0 - y } else { y };
            y *= exp(neg_rate_h * v.abs());
            i = i_cmd + (i - i_cmd) * p.lag;
            let k = if j + 1 == p.substeps { p.half_h } else { p.h };
            v = kick_step(v, i, s, y, k);
        }
        fr.s = s;
        fr.y = y;
        st.x = x;
        st.v = v;
        st.current = i;
        true
    }

    #[inline(always)]
    fn unit_dahl(st: &mut PlantState<Self>) -> Option<&mut PlantState<DahlState>> {
        st.friction.unit_shape.then_some(st)
    }

    /// The lanes' substeps interleaved, so that their exponentials overlap in the processor;
    /// each lane does exactly the arithmetic of [`FrictionState::advance_fused`]. Four lanes
    /// on the AVX2 path run in one vector register, eight in two (`advance_avx2`), the same bits.
    #[inline(always)]
    fn advance_fused_lanes<const LANES: usize>(
        plant: &Plant,
        st: &mut [&mut PlantState<Self>; LANES],
        i_cmd: [f64; LANES],
        f_noise: [f64; LANES],
        simd: Simd,
    ) -> bool {
        if !st.iter().all(|s| s.friction.unit_shape) {
            return false;
        }
        avx2_lanes!(advance_avx2::<LANES>, simd, plant, st, i_cmd, f_noise);
        let _ = simd;
        let p = plant;
        let mut a_ext = [0.0; LANES];
        let (mut x, mut v, mut i) = ([0.0; LANES], [0.0; LANES], [0.0; LANES]);
        let (mut s, mut y) = ([0.0; LANES], [0.0; LANES]);
        let (mut fc_m, mut neg_rate_h) = ([0.0; LANES], [0.0; LANES]);
        for l in 0..LANES {
            a_ext[l] = p.bias_m + f_noise[l] * p.inv_m;
            (x[l], v[l], i[l]) = (st[l].x, st[l].v, st[l].current);
            let fr = &st[l].friction;
            (s[l], y[l]) = (fr.s, fr.y);
            fc_m[l] = fr.fc * p.inv_m;
            neg_rate_h[l] = -fr.rate * p.h;
        }
        let kick_step = |l: usize, v: f64, i: f64, s: f64, y: f64, k: f64| {
            let ks = k * fc_m[l] * s;
            v * (1.0 - k * p.c_m) + k * (a_ext[l] + p.kf_m * i) - ks + ks * y
        };
        for l in 0..LANES {
            v[l] = kick_step(l, v[l], i[l], s[l], y[l], p.half_h);
        }
        for j in 0..p.substeps {
            let k = if j + 1 == p.substeps { p.half_h } else { p.h };
            for l in 0..LANES {
                x[l] += p.h * v[l];
                let flip = v[l] * s[l] < 0.0;
                s[l] = if flip { -s[l] } else { s[l] };
                y[l] = if flip { 2.0 - y[l] } else { y[l] };
                y[l] *= exp(neg_rate_h[l] * v[l].abs());
                i[l] = i_cmd[l] + (i[l] - i_cmd[l]) * p.lag;
                v[l] = kick_step(l, v[l], i[l], s[l], y[l], k);
            }
        }
        for (l, st) in st.iter_mut().enumerate() {
            st.x = x[l];
            st.v = v[l];
            st.current = i[l];
            st.friction.s = s[l];
            st.friction.y = y[l];
        }
        true
    }
}

/// [`FrictionState::advance_fused_lanes`] of `LANES = 4 G` shape-1 lanes with AVX2: the
/// lanes loaded into [`DahlLanes`], advanced, stored back.
///
/// # Safety
/// The CPU must have AVX2.
#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2")]
unsafe fn advance_avx2<const G: usize, const LANES: usize>(
    p: &Plant,
    st: &mut [&mut PlantState<DahlState>; LANES],
    i_cmd: [f64; LANES],
    f_noise: [f64; LANES],
) {
    use crate::simd::lanes_of;
    debug_assert_eq!(LANES, 4 * G);
    let mut lanes = DahlLanes::<G>::load(p, |l| &*st[l]);
    lanes.advance(p, lanes_of(|l| i_cmd[l]), lanes_of(|l| f_noise[l]));
    lanes.store(|l, x, v, i, s, y| {
        let st = &mut st[l];
        (st.x, st.v, st.current, st.friction.s, st.friction.y) = (x, v, i, s, y);
    });
}

/// The plant state of `4 G` shape-1 Dahl lanes without a structural mode in AVX2 registers
/// (lane `4g + k` in element `k` of the `g`-th register of each quantity): position \[m\],
/// velocity \[m/s\], current \[A\], the friction's direction and `y`, and each lane's constants
/// `fc/m` \[m/s²\] and `-rate h` \[s/m\]. [`DahlLanes::advance`] is
/// [`FrictionState::advance_fused`] on each lane, the same operations in the same order (no
/// FMA), the exponential [`crate::exp::exp_avx2`]: each lane's bits are those of the scalar
/// kernel. With `G = 2` the two groups' substeps are independent chains side by side, so that
/// one group's exponential runs while the other's waits on its own.
#[cfg(target_arch = "x86_64")]
#[derive(Clone, Copy)]
pub(crate) struct DahlLanes<const G: usize> {
    /// Position \[m\].
    pub(crate) x: [core::arch::x86_64::__m256d; G],
    /// Velocity \[m/s\].
    pub(crate) v: [core::arch::x86_64::__m256d; G],
    /// Coil current \[A\].
    pub(crate) i: [core::arch::x86_64::__m256d; G],
    s: [core::arch::x86_64::__m256d; G],
    y: [core::arch::x86_64::__m256d; G],
    fc_m: [core::arch::x86_64::__m256d; G],
    neg_rate_h: [core::arch::x86_64::__m256d; G],
}

#[cfg(target_arch = "x86_64")]
impl<const G: usize> DahlLanes<G> {
    /// The lanes' states (`lane(l)`: lane `l`'s, shape 1) on plant `p`.
    #[target_feature(enable = "avx2")]
    #[inline]
    pub(crate) fn load<'a>(p: &Plant, lane: impl Fn(usize) -> &'a PlantState<DahlState>) -> Self {
        use crate::simd::lanes_of;
        use core::arch::x86_64::*;
        let (sign, inv_m, h) = (
            _mm256_set1_pd(-0.0),
            _mm256_set1_pd(p.inv_m),
            _mm256_set1_pd(p.h),
        );
        Self {
            x: lanes_of(|l| lane(l).x),
            v: lanes_of(|l| lane(l).v),
            i: lanes_of(|l| lane(l).current),
            s: lanes_of(|l| lane(l).friction.s),
            y: lanes_of(|l| lane(l).friction.y),
            fc_m: lanes_of(|l| lane(l).friction.fc).map(|fc| _mm256_mul_pd(fc, inv_m)),
            neg_rate_h: lanes_of(|l| lane(l).friction.rate)
                .map(|r| _mm256_mul_pd(_mm256_xor_pd(r, sign), h)),
        }
    }

    /// Hands each lane's state to `f(lane, x, v, current, s, y)`.
    #[target_feature(enable = "avx2")]
    #[inline]
    pub(crate) fn store(&self, mut f: impl FnMut(usize, f64, f64, f64, f64, f64)) {
        use core::arch::x86_64::_mm256_storeu_pd;
        for g in 0..G {
            let mut by_quantity = [[0.0; 4]; 5];
            for (o, r) in by_quantity
                .iter_mut()
                .zip([self.x, self.v, self.i, self.s, self.y])
            {
                // SAFETY: `o` holds four doubles; the store needs no alignment.
                unsafe { _mm256_storeu_pd(o.as_mut_ptr(), r[g]) };
            }
            let [x, v, i, s, y] = by_quantity;
            for k in 0..4 {
                f(4 * g + k, x[k], v[k], i[k], s[k], y[k]);
            }
        }
    }

    /// One control period of every lane on plant `p` under its current command `i_cmd` \[A\]
    /// and force disturbance `f_noise` \[N\].
    ///
    /// # Safety
    /// The CPU must have AVX2 (inlined into its caller's AVX2 code).
    #[inline(always)]
    pub(crate) unsafe fn advance(
        &mut self,
        p: &Plant,
        i_cmd: [core::arch::x86_64::__m256d; G],
        f_noise: [core::arch::x86_64::__m256d; G],
    ) {
        use core::arch::x86_64::*;
        let all = _mm256_set1_pd;
        let (add, sub, mul) = (_mm256_add_pd, _mm256_sub_pd, _mm256_mul_pd);
        let sign = all(-0.0);
        let (bias_m, inv_m, h) = (all(p.bias_m), all(p.inv_m), all(p.h));
        let a_ext = f_noise.map(|f| add(bias_m, mul(f, inv_m)));
        let Self {
            x,
            v,
            i,
            s,
            y,
            fc_m,
            neg_rate_h,
        } = self;
        let (c_m, kf_m, lag) = (all(p.c_m), all(p.kf_m), all(p.lag));
        let kick_step = |g: usize, v, i, s, y, k| {
            let ks = mul(mul(k, fc_m[g]), s);
            let decay = sub(all(1.0), mul(k, c_m));
            add(
                sub(add(mul(v, decay), mul(k, add(a_ext[g], mul(kf_m, i)))), ks),
                mul(ks, y),
            )
        };
        for g in 0..G {
            v[g] = kick_step(g, v[g], i[g], s[g], y[g], all(p.half_h));
        }
        for j in 0..p.substeps {
            let k = all(if j + 1 == p.substeps { p.half_h } else { p.h });
            for g in 0..G {
                x[g] = add(x[g], mul(h, v[g]));
                let flip = _mm256_cmp_pd::<_CMP_LT_OQ>(mul(v[g], s[g]), _mm256_setzero_pd());
                s[g] = _mm256_blendv_pd(s[g], _mm256_xor_pd(s[g], sign), flip);
                y[g] = _mm256_blendv_pd(y[g], sub(all(2.0), y[g]), flip);
                let decay = crate::exp::exp_avx2(mul(neg_rate_h[g], _mm256_andnot_pd(sign, v[g])));
                y[g] = mul(y[g], decay);
                i[g] = add(i_cmd[g], mul(sub(i[g], i_cmd[g]), lag));
                v[g] = kick_step(g, v[g], i[g], s[g], y[g], k);
            }
        }
    }
}

/// Exact solution of `dy/du = -y^i` over `u >= 0` for `i != 1`.
fn shaped_relax(y: f64, shape: f64, u: f64) -> f64 {
    let e = 1.0 - shape;
    let base = libm::pow(y, e) - e * u;
    if shape < 1.0 && base <= 0.0 {
        0.0
    } else {
        libm::pow(base, 1.0 / e)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::friction::FrictionModel;

    /// Reference: eq. 3 integrated by a fine classical RK4 in displacement.
    fn rk4_force(p: Dahl, f0: f64, x0: f64, x1: f64, n: usize) -> f64 {
        let s = (x1 - x0).signum();
        let g = |f: f64| p.sigma * (1.0 - f / p.fc * s).max(0.0).powf(p.shape);
        let h = (x1 - x0) / n as f64;
        let mut f = f0;
        for _ in 0..n {
            let k1 = g(f);
            let k2 = g(f + 0.5 * h * k1);
            let k3 = g(f + 0.5 * h * k2);
            let k4 = g(f + h * k3);
            f += h / 6.0 * (k1 + 2.0 * k2 + 2.0 * k3 + k4);
        }
        f
    }

    #[test]
    fn exact_update_matches_rk4_for_several_shapes() {
        for &shape in &[0.5, 1.0, 1.5, 2.0] {
            let p = Dahl::new(8.66e6, 0.64, shape).unwrap();
            for &(f0, dx) in &[(0.0, 50e-9), (0.3, -120e-9), (-0.6, 30e-9), (0.6, 1e-6)] {
                let mut st = p.state(f0).unwrap();
                st.move_by(dx);
                let reference = rk4_force(p, f0, 0.0, dx, 20_000);
                assert!(
                    (st.force() - reference).abs() < 1e-8,
                    "shape {shape}, f0 {f0}, dx {dx}: {} vs {reference}",
                    st.force()
                );
            }
        }
    }

    #[test]
    fn slope_is_sigma_at_zero_force_and_zero_at_saturation() {
        let p = Dahl::new(8.66e6, 0.64, 1.0).unwrap();
        let st = p.state(0.0).unwrap();
        assert_eq!(st.slope(), 8.66e6);
        let mut st = p.state(0.0).unwrap();
        st.move_by(1e-3);
        assert!(st.slope() < 1e-6 && (st.force() - 0.64).abs() < 1e-12);
        // After reversal from saturation the slope doubles (y = 2).
        st.move_by(-1e-15);
        assert!((st.slope() - 2.0 * 8.66e6).abs() < 1.0);
    }

    #[test]
    fn zero_step_keeps_direction_and_force() {
        let p = Dahl::new(1e6, 1.0, 1.0).unwrap();
        let mut st = p.state(-0.5).unwrap();
        let before = st;
        st.move_by(0.0);
        assert_eq!(st, before);
        assert_eq!(st.direction(), -1.0);
    }

    #[test]
    fn rejects_bad_parameters() {
        assert!(Dahl::new(-1.0, 1.0, 1.0).is_err());
        assert!(Dahl::new(1.0, 0.0, 1.0).is_err());
        assert!(Dahl::new(1.0, 1.0, f64::NAN).is_err());
        assert!(Dahl::new(1.0, 1.0, 1.0).unwrap().state(1.5).is_err());
    }

    #[test]
    fn fit_costs_agree_with_force_along_path() {
        let path: Vec<f64> = (0..500).map(|k| 1e-7 * (k as f64 * 0.05).sin()).collect();
        let truth = Dahl::new(8.66e6, 0.64, 1.0).unwrap();
        let target: Vec<f64> = truth
            .force_along_path(&path, &[], 0.1)
            .unwrap()
            .iter()
            .map(|f| f + 0.02)
            .collect();
        let costs = fit_costs(
            &path,
            &target,
            &[[8.66e6, 0.64, 1.0, 0.1 / 0.64], [4e6, 0.5, 1.5, 0.0]],
        )
        .unwrap();
        assert!(costs[0].0 < 1e-20 && (costs[0].1 - 0.02).abs() < 1e-12);
        let other = Dahl::new(4e6, 0.5, 1.5)
            .unwrap()
            .force_along_path(&path, &[], 0.0)
            .unwrap();
        let r: Vec<f64> = target.iter().zip(&other).map(|(y, f)| y - f).collect();
        let b = r.iter().sum::<f64>() / r.len() as f64;
        let sse: f64 = r.iter().map(|v| (v - b).powi(2)).sum();
        assert!((costs[1].0 - sse).abs() <= 1e-12 * sse && (costs[1].1 - b).abs() < 1e-12);
        assert!(fit_costs(&path, &target[1..], &[[1.0, 1.0, 1.0, 0.0]]).is_err());
        assert!(fit_costs(&path, &target, &[[1.0, 1.0, 1.0, 2.0]]).is_err());
    }

    /// Fails if the AVX2 kernel of four lanes (one register) differs in any bit of any lane's
    /// state from the portable one (itself the scalar kernel's arithmetic per lane): 20 000
    /// periods of twelve lanes (three groups of four) with random commands and disturbances, each lane its own friction (one stiff
    /// and weak enough to take the exponential's far path while sliding), reversals included.
    #[test]
    fn avx2_lanes_equal_portable_lanes_bit_for_bit() {
        use rand::{Rng, SeedableRng};
        if !Simd::Avx2.available() {
            return;
        }
        let plant = Plant::new(&crate::Stage::als130h());
        let frictions = [
            Dahl::new(8.66e6, 0.64, 1.0).unwrap(),
            Dahl::new(3e6, 0.3, 1.0).unwrap(),
            Dahl::new(3e7, 0.02, 1.0).unwrap(),
            Dahl::new(1e7, 1.5, 1.0).unwrap(),
        ];
        let start = |l: usize| {
            let d = frictions[l % 4];
            PlantState {
                x: 1e-3 * l as f64,
                v: 0.0,
                deflection: 0.0,
                deflection_rate: 0.0,
                current: 0.0,
                friction: d.state((0.1 - 0.05 * l as f64) * d.fc).unwrap(),
            }
        };
        let mut a: Vec<PlantState> = (0..12).map(start).collect();
        let mut b = a.clone();
        let mut rng = rand_xoshiro::Xoshiro256PlusPlus::seed_from_u64(5);
        let mut flips = 0;
        for _ in 0..20_000 {
            let i_cmd: [f64; 12] = core::array::from_fn(|_| rng.random_range(-3.0..3.0));
            let f_noise: [f64; 12] = core::array::from_fn(|_| rng.random_range(-0.5..0.5));
            let before = a[0].friction.s;
            for (states, simd) in [(&mut a, Simd::Portable), (&mut b, Simd::Avx2)] {
                for ((four, i4), f4) in states
                    .chunks_mut(4)
                    .zip(i_cmd.chunks(4))
                    .zip(f_noise.chunks(4))
                {
                    let four: &mut [PlantState; 4] = four.try_into().unwrap();
                    let (i4, f4) = (i4.try_into().unwrap(), f4.try_into().unwrap());
                    plant.advance_lanes(four.each_mut(), i4, f4, simd);
                }
            }
            flips += usize::from(a[0].friction.s != before);
            for (l, (p, q)) in a.iter().zip(&b).enumerate() {
                let bits = |s: &PlantState| {
                    [s.x, s.v, s.current, s.friction.s, s.friction.y].map(f64::to_bits)
                };
                assert_eq!(bits(p), bits(q), "lane {l}");
            }
        }
        assert!(flips > 100, "only {flips} reversals");
    }
}
