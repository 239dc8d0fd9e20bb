//! # niasa-control
//!
//! The per-sample control laws of niasa — the PID of the paper's eq. 2 with velocity,
//! acceleration and snap feedforward, NIASA (eq. 4, with its Dahl model) and the compensators
//! (disturbance observer, dither, friction feedforward, friction observer, variable-gain integral, NPID, HIGS, reset
//! PID, impulsive control) — as a drive runs them: `#![no_std]`, no allocation, generic over
//! `f32` and `f64` ([`Real`]).
//!
//! niasa-core runs its controllers through this crate (one source of truth: the simulator's
//! f64 commands are this code's; its f32 build runs in the loop with
//! `controller_precision="f32"`). Friction feedforward is here for the models this crate
//! carries (every friction model of the simulator: Dahl, Maxwell-slip, LuGre, GMS and
//! elastoplastic, [`friction_feedforward`]). The external law is itself a C ABI.
//!
//! A law is an immutable parameter struct of per-sample coefficients (built from SI gains by
//! its `new`, or filled by a drive from `niasa export`) and a mutable state ([`Law::start`]
//! makes a fresh one; starting again is the reset). Each sample, [`update`] takes the
//! reference (metres or counts, [`Reference`]), the measured position in integer encoder
//! counts and the feedforward's velocity and acceleration, and returns the force command (N).
//! The f64 path with metre references repeats niasa-core's arithmetic operation for operation
//! (see [`input`]); niasa-core itself feeds metres ([`Sensor::read_meters`], a simulated stage
//! may have no encoder) and the snap input of [`Law::step`].
#![no_std]
#![warn(missing_docs)]

#[macro_use]
mod law_parts;

pub mod dahl;
pub mod disturbance_observer;
pub mod dither;
pub mod elastoplastic;
pub mod error;
pub mod exp;
pub mod friction_feedforward;
pub mod friction_observer;
pub mod gms;
pub mod higs;
pub mod impulsive;
pub mod input;
pub mod lugre;
pub mod maxwell_slip;
pub mod move_end;
pub mod niasa;
pub mod npid;
pub mod pid;
pub mod real;
pub mod reset_pid;
pub mod variable_gain;

pub use dahl::{DahlParams, DahlState};
pub use disturbance_observer::{DisturbanceObserverParams, DisturbanceObserverState};
pub use dither::{DitherParams, DitherState};
pub use elastoplastic::{ElastoplasticModel, ElastoplasticParams, ElastoplasticState};
pub use error::{InvalidParameter, Result};
pub use friction_feedforward::{
    FeedforwardDrive, FeedforwardModel, FrictionFeedforwardParams, FrictionFeedforwardState,
};
pub use friction_observer::{FrictionObserverParams, FrictionObserverState};
pub use gms::{GmsModel, GmsParams, GmsState};
pub use higs::{HigsParams, HigsState};
pub use impulsive::{ImpulsiveParams, ImpulsiveState};
pub use input::{Measurement, Reference, Sensor};
pub use lugre::{LuGreModel, LuGreParams, LuGreState};
pub use maxwell_slip::{MaxwellSlipParams, MaxwellSlipState};
pub use niasa::{NiasaParams, NiasaState};
pub use npid::{NpidParams, NpidState};
pub use pid::{Loop, PidCore, PidGains, PidParams, PidState};
pub use real::Real;
pub use reset_pid::{ResetMode, ResetPidParams, ResetPidState};
pub use variable_gain::{VariableGainParams, VariableGainState};

/// Where a law starts.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Start<T> {
    /// The reference at the first sample.
    pub reference: Reference<T>,
    /// The measured position before the first sample (counts) (the simulator's noise-free
    /// reading of the start position).
    pub counts: i64,
    /// The measured position before the first sample (m), when the law is fed metres
    /// ([`Sensor::read_meters`], a simulated stage that may have no encoder); `None`: `counts ·
    /// resolution`.
    pub measured: Option<T>,
    /// Integral term (N) (clamped to the force limit).
    pub integral: T,
    /// Model friction F̂ (N) of a law with a friction model (ignored by the others).
    pub friction_model: T,
}

impl<T: Real> Start<T> {
    /// A start at rest: reference and reading `counts`, no integral, no model friction.
    pub fn at_rest(reference: Reference<T>, counts: i64) -> Self {
        Self {
            reference,
            counts,
            measured: None,
            integral: T::ZERO,
            friction_model: T::ZERO,
        }
    }

    /// The encoder's memory at the start, for encoder resolution `resolution` (m).
    #[inline]
    pub fn sensor(&self, resolution: T) -> Sensor<T> {
        match self.measured {
            Some(x) => Sensor::at(x),
            None => Sensor::new(self.counts, resolution),
        }
    }

    /// The error (m) at the start (the derivative's previous error).
    #[inline]
    pub fn error(&self, resolution: T) -> T {
        match (self.measured, self.reference) {
            (Some(x), Reference::Meters(r)) => r - x,
            _ => Sensor::error(self.reference, self.counts, resolution),
        }
    }

    fn validate(&self) -> Result<()> {
        let finite = |name, x: T, unit| {
            if x.is_finite() {
                Ok(())
            } else {
                Err(InvalidParameter {
                    name,
                    value: f64::NAN,
                    unit,
                    reason: "must be finite",
                })
            }
        };
        if let Reference::Meters(r) = self.reference {
            finite("start.reference", r, "m")?;
        }
        if let Some(x) = self.measured {
            finite("start.measured", x, "m")?;
        }
        finite("start.integrator", self.integral, "N")?;
        finite("start.friction_model", self.friction_model, "N")
    }
}

/// A control law: its parameters (`Self`) and its running state.
pub trait Law<T: Real>: Copy {
    /// The running state.
    type State: Copy;

    /// The base PID's coefficients.
    fn base(&self) -> &PidParams<T>;

    /// The base PID's coefficients, to change (e.g. [`PidParams::snap`]).
    fn base_mut(&mut self) -> &mut PidParams<T>;

    /// A fresh state at `start` (also the reset).
    fn start(&self, start: &Start<T>) -> Result<Self::State>;

    /// The state's encoder memory.
    fn sensor(state: &mut Self::State) -> &mut Sensor<T>;

    /// The state's PID part (its integral term).
    fn pid(state: &Self::State) -> &PidCore<T>;

    /// The law's model friction F̂ (N) (its disturbance estimate for an observer; 0 for a law
    /// without a model).
    #[inline(always)]
    fn model_force(&self, state: &Self::State) -> T {
        let _ = state;
        T::ZERO
    }

    /// One sample on measurement `m`: the force command (N) with feedforward velocity `vff`
    /// [m/s], acceleration `aff` [m/s²] and snap `sff` [m/s⁴].
    fn step(&self, state: &mut Self::State, m: &Measurement<T>, vff: T, aff: T, sff: T) -> T;
}

/// One control sample of `law`: the force command (N) for reference `reference`, measured
/// position `counts` (counts), feedforward velocity `vff` [m/s] and acceleration `aff` [m/s²]
/// (no snap input: a drive's trajectory generator adds the snap term itself).
#[inline(always)]
pub fn update<T: Real, L: Law<T>>(
    law: &L,
    state: &mut L::State,
    reference: Reference<T>,
    counts: i64,
    vff: T,
    aff: T,
) -> T {
    let m = L::sensor(state).read(reference, counts, law.base().resolution);
    law.step(state, &m, vff, aff, T::ZERO)
}
