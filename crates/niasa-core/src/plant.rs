//! Mechanical integration of the stage over one control period.
//!
//! `m·ẍ = Kf·i + F_bias + F_noise - F_r - c·ẋ` under a zero-order hold of the current command,
//! integrated with velocity Verlet (kick–drift–kick) on `substeps` equal substeps. Each drift
//! advances the friction state over its displacement and duration by the model's own exact or
//! stable update (see [`crate::friction`]), so the stiff friction never meets an explicit time
//! step. The integration is generic over the friction state; a model may supply a fused
//! arrangement of the same arithmetic ([`FrictionState::advance_fused`]: shape-1 Dahl, the hot
//! path, in [`crate::friction`]'s Dahl file). For a friction-free, undamped stage Verlet is exact
//! for the piecewise-constant force, which makes the linear limit a sharp test. The viscous term
//! uses the half-step velocity; its error is of order `c·h/m` (≈ 1e-4 for c = 10 N·s/m).
//!
//! With a structural mode ([`crate::mode`]) the state adds the motor-load deflection and its
//! rate, and each substep is the mode's exact linear flow under the held motor force, between
//! half kicks of the friction on the load (Strang splitting, second order in the friction,
//! exact in everything linear): the rigid path is untouched, so a stage without a mode gives
//! the same bits as before.

use crate::friction::{Dahl, DahlState, FrictionState};
use crate::mode::ModeDiscretisation;
use crate::simd::Simd;
use crate::stage::Stage;

/// State of the mechanics, with friction state `S`.
#[derive(Debug, Clone, Copy)]
pub struct PlantState<S = DahlState> {
    /// Position \[m\] (of the load, where the encoder is, with a structural mode).
    pub x: f64,
    /// Velocity \[m/s\] (of the load, with a structural mode).
    pub v: f64,
    /// Motor position minus load position \[m\] (0 without a structural mode).
    pub deflection: f64,
    /// Rate of [`PlantState::deflection`] \[m/s\].
    pub deflection_rate: f64,
    /// Coil current \[A\].
    pub current: f64,
    /// Friction state (a zero-stiffness Dahl state for a friction-free stage).
    pub friction: S,
}

/// A friction model that never produces force: the friction-free stage.
pub(crate) const NO_FRICTION: Dahl = Dahl {
    sigma: 0.0,
    fc: 1.0,
    shape: 1.0,
};

/// Per-period constants of the plant integration.
#[derive(Debug, Clone, Copy)]
pub struct Plant {
    pub(crate) inv_m: f64,
    pub(crate) kf_m: f64,
    pub(crate) c_m: f64,
    pub(crate) bias_m: f64,
    pub(crate) h: f64,
    pub(crate) half_h: f64,
    pub(crate) lag: f64,
    pub(crate) substeps: usize,
    /// The structural mode's exact substep, if any.
    mode: Option<ModeDiscretisation>,
    /// Motor force per ampere \[N/A\] and bias force \[N\] (the mode's input is a force).
    kf: f64,
    bias: f64,
}

impl Plant {
    /// Constants for `stage` (assumed validated).
    pub fn new(stage: &Stage) -> Self {
        let h = stage.period() / stage.substeps as f64;
        let inv_m = 1.0 / stage.mass;
        Self {
            inv_m,
            kf_m: stage.force_constant * inv_m,
            c_m: stage.viscous * inv_m,
            bias_m: stage.bias_force * inv_m,
            h,
            half_h: 0.5 * h,
            lag: stage.amplifier().lag_factor(h),
            substeps: stage.substeps,
            mode: stage
                .mode
                .map(|m| ModeDiscretisation::new(&m, stage.mass, stage.viscous, h)),
            kf: stage.force_constant,
            bias: stage.bias_force,
        }
    }

    /// Whether the stage has a structural mode.
    #[cfg(target_arch = "x86_64")]
    pub(crate) fn has_mode(&self) -> bool {
        self.mode.is_some()
    }

    /// Gives `st`'s friction new parameters `model`, keeping its force (clipped to the new
    /// bound) and its remembered direction.
    pub fn set_friction<S: FrictionState>(&self, st: &mut PlantState<S>, model: &S::Model) {
        st.friction = st.friction.reparametrised(model);
    }

    /// Sets the current for the coming period: an ideal amplifier jumps to the command.
    #[inline(always)]
    pub fn start_period<S>(&self, st: &mut PlantState<S>, current_command: f64) {
        if self.lag == 0.0 {
            st.current = current_command;
        }
    }

    /// Advances `st` over one control period with current command `i_cmd` \[A\] and force
    /// disturbance `f_noise` \[N\].
    #[inline(always)]
    pub fn advance<S: FrictionState>(&self, st: &mut PlantState<S>, i_cmd: f64, f_noise: f64) {
        if let Some(mode) = &self.mode {
            self.advance_flexible(mode, st, i_cmd, f_noise);
        } else if !S::advance_fused(self, st, i_cmd, f_noise) {
            self.advance_general(st, i_cmd, f_noise);
        }
    }

    /// Any model: Verlet with [`FrictionState::advance`] on each drift.
    fn advance_general<S: FrictionState>(&self, st: &mut PlantState<S>, i_cmd: f64, f_noise: f64) {
        let a_ext = self.bias_m + f_noise * self.inv_m;
        let (mut x, mut v, mut i) = (st.x, st.v, st.current);
        // Advanced in place: a copy of a large state (a slip model's elements) costs more
        // than the substeps it would keep in registers.
        let fr = &mut st.friction;
        let accel =
            |i: f64, fr: &S, v: f64| a_ext + self.kf_m * i - fr.force() * self.inv_m - self.c_m * v;
        v += self.half_h * accel(i, fr, v);
        for j in 0..self.substeps {
            let dx = self.h * v;
            x += dx;
            fr.advance(dx, self.h);
            i = i_cmd + (i - i_cmd) * self.lag;
            let kick = if j + 1 == self.substeps {
                self.half_h
            } else {
                self.h
            };
            v += kick * accel(i, fr, v);
        }
        st.x = x;
        st.v = v;
        st.current = i;
    }

    /// With a structural mode: half kick of the friction on the load, then per substep the
    /// exact flow under the held motor force, the friction advanced over the load's
    /// displacement, and a kick of the new friction force (a half kick after the last).
    ///
    /// Each kick is carried into the next flow rather than applied first: the flow is linear,
    /// so `Φ (s + Δv e) = Φ s + Δv Φ e` (`e`: the kick's direction, `-1` on the load's velocity,
    /// `+1` on the deflection rate), and the load's displacement waits on the friction force
    /// for two products and a sum, not for the kick and a whole row of the flow.
    fn advance_flexible<S: FrictionState>(
        &self,
        mode: &ModeDiscretisation,
        st: &mut PlantState<S>,
        i_cmd: f64,
        f_noise: f64,
    ) {
        let mut s = [st.x, st.v, st.deflection, st.deflection_rate];
        let mut i = st.current;
        let fr = &mut st.friction;
        let external = self.bias + f_noise;
        // The pending kick's velocity change on the load [m/s].
        let mut dv = fr.force() * (self.half_h * mode.inv_load);
        for j in 0..self.substeps {
            i = i_cmd + (i - i_cmd) * self.lag;
            let (next, dx) = mode.flow_kicked(s, dv, self.kf * i + external);
            s = next;
            fr.advance(dx, self.h);
            let k = if j + 1 == self.substeps {
                self.half_h
            } else {
                self.h
            };
            dv = fr.force() * (k * mode.inv_load);
        }
        s[1] -= dv;
        s[3] += dv;
        [st.x, st.v, st.deflection, st.deflection_rate] = s;
        st.current = i;
    }

    /// [`Plant::advance`] for `LANES` independent states at once, each with its own current
    /// command and force disturbance. Each lane does exactly the arithmetic of
    /// [`Plant::advance`] (bit-for-bit the same result); a model's fused kernel
    /// ([`FrictionState::advance_fused_lanes`]) may interleave the lanes' substeps, or run them
    /// in one vector register on the instruction-set path `simd`.
    #[inline(always)]
    pub fn advance_lanes<S: FrictionState, const LANES: usize>(
        &self,
        mut st: [&mut PlantState<S>; LANES],
        i_cmd: [f64; LANES],
        f_noise: [f64; LANES],
        simd: Simd,
    ) {
        if self.mode.is_none() && S::advance_fused_lanes(self, &mut st, i_cmd, f_noise, simd) {
            return;
        }
        for (l, s) in st.into_iter().enumerate() {
            self.advance(s, i_cmd[l], f_noise[l]);
        }
    }
}

/// The friction of `4 G` lanes in AVX2 registers (lane `4g + k` in element `k` of group `g`),
/// as [`Plant::advance_general_avx2`] moves it: each method the operations of the scalar
/// [`FrictionState`]'s on each lane, in order, so its bits.
#[cfg(target_arch = "x86_64")]
pub(crate) trait FrictionLanes<const G: usize> {
    /// Group `g`'s friction force \[N\] ([`FrictionState::force`]).
    ///
    /// # Safety
    /// The CPU must have AVX2 (inlined into the caller's AVX2 code).
    unsafe fn force(&self, g: usize) -> core::arch::x86_64::__m256d;

    /// Moves group `g` over a substep with displacement `dx` \[m\]
    /// ([`FrictionState::advance`], the substep the plant's).
    ///
    /// # Safety
    /// The CPU must have AVX2 (inlined into the caller's AVX2 code).
    unsafe fn advance(&mut self, g: usize, dx: core::arch::x86_64::__m256d);
}

#[cfg(target_arch = "x86_64")]
impl Plant {
    /// [`Plant::advance_general`] of `LANES = 4 G` lanes without a structural mode in AVX2
    /// registers, their friction `fr` (loaded from and stored back into `st` by the caller):
    /// half kick, then per substep the drift, the friction moved over it, the current's lag and
    /// a kick, each lane the scalar scheme's IEEE operations in the same order (no FMA), so
    /// its bits. The `G` groups' substeps are independent chains side by side.
    ///
    /// # Safety
    /// The CPU must have AVX2.
    #[target_feature(enable = "avx2")]
    pub(crate) unsafe fn advance_general_avx2<
        S: FrictionState,
        const G: usize,
        const LANES: usize,
    >(
        &self,
        st: &mut [&mut PlantState<S>; LANES],
        fr: &mut impl FrictionLanes<G>,
        i_cmd: [f64; LANES],
        f_noise: [f64; LANES],
    ) {
        use crate::simd::{each_lane, lanes_of};
        use core::arch::x86_64::*;
        debug_assert_eq!(LANES, 4 * G);
        let all = _mm256_set1_pd;
        let (add, sub, mul) = (_mm256_add_pd, _mm256_sub_pd, _mm256_mul_pd);
        let mut x = lanes_of::<G>(|l| st[l].x);
        let mut v = lanes_of::<G>(|l| st[l].v);
        let mut i = lanes_of::<G>(|l| st[l].current);
        let i_cmd = lanes_of::<G>(|l| i_cmd[l]);
        let f_noise = lanes_of::<G>(|l| f_noise[l]);
        let (inv_m, kf_m, c_m) = (all(self.inv_m), all(self.kf_m), all(self.c_m));
        let (h, lag) = (all(self.h), all(self.lag));
        let mut a_ext = [_mm256_setzero_pd(); G];
        for g in 0..G {
            a_ext[g] = add(all(self.bias_m), mul(f_noise[g], inv_m));
        }
        // `a_ext + kf_m i - F inv_m - c_m v`, left to right.
        let accel =
            |g: usize, i, f, v| sub(sub(add(a_ext[g], mul(kf_m, i)), mul(f, inv_m)), mul(c_m, v));
        for g in 0..G {
            v[g] = add(
                v[g],
                mul(all(self.half_h), accel(g, i[g], fr.force(g), v[g])),
            );
        }
        for j in 0..self.substeps {
            let k = all(if j + 1 == self.substeps {
                self.half_h
            } else {
                self.h
            });
            for g in 0..G {
                let dx = mul(h, v[g]);
                x[g] = add(x[g], dx);
                fr.advance(g, dx);
                i[g] = add(i_cmd[g], mul(sub(i[g], i_cmd[g]), lag));
                v[g] = add(v[g], mul(k, accel(g, i[g], fr.force(g), v[g])));
            }
        }
        each_lane(&x, |l, e| st[l].x = e);
        each_lane(&v, |l, e| st[l].v = e);
        each_lane(&i, |l, e| st[l].current = e);
    }
}

/// The check of a model's AVX2 plant lanes: `periods` control periods of the lanes `start`
/// (four or eight, in one call) on the default stage without its bias force, random currents in ±3 A and disturbances in ±0.5 N (seeded
/// `seed`) except lane `held.0`'s, held at `(held.1, held.2)`, on the portable path and on the
/// AVX2 path side by side; fails unless `bits` of every lane agree after every period. The
/// AVX2 lanes' end states, and the periods in which lane 0's `direction` changed.
#[cfg(test)]
pub(crate) fn avx2_against_portable<S: FrictionState>(
    start: &[PlantState<S>],
    periods: usize,
    seed: u64,
    held: (usize, f64, f64),
    bits: impl Fn(&PlantState<S>) -> Vec<u64>,
    direction: impl Fn(&PlantState<S>) -> f64,
) -> (Vec<PlantState<S>>, usize) {
    use rand::{Rng, SeedableRng};
    let plant = Plant::new(&Stage {
        bias_force: 0.0,
        ..Stage::als130h()
    });
    let mut rng = rand_xoshiro::Xoshiro256PlusPlus::seed_from_u64(seed);
    let (mut a, mut b) = (start.to_vec(), start.to_vec());
    let mut flips = 0;
    for _ in 0..periods {
        let mut i_cmd: [f64; 8] = core::array::from_fn(|_| rng.random_range(-3.0..3.0));
        let mut f_noise: [f64; 8] = core::array::from_fn(|_| rng.random_range(-0.5..0.5));
        (i_cmd[held.0], f_noise[held.0]) = (held.1, held.2);
        let before = direction(&a[0]);
        for (states, simd) in [(&mut a, Simd::Portable), (&mut b, Simd::Avx2)] {
            if let Ok(eight) = <&mut [PlantState<S>; 8]>::try_from(states.as_mut_slice()) {
                plant.advance_lanes(eight.each_mut(), i_cmd, f_noise, simd);
            } else if let Ok(four) = <&mut [PlantState<S>; 4]>::try_from(states.as_mut_slice()) {
                let (i4, f4) = (i_cmd[..4].try_into(), f_noise[..4].try_into());
                plant.advance_lanes(four.each_mut(), i4.unwrap(), f4.unwrap(), simd);
            } else {
                panic!("four or eight lanes, not {}", start.len());
            }
        }
        flips += usize::from(direction(&a[0]) != before);
        for (l, (p, q)) in a.iter().zip(&b).enumerate() {
            assert_eq!(bits(p), bits(q), "lane {l} of {}", start.len());
        }
    }
    (b, flips)
}
