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
