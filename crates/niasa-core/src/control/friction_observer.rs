//! A friction observer with pre-sliding memory: a Maxwell-slip model driven by the measured
//! position and corrected by the error (the structure of the LuGre observer of Canudas de Wit,
//! Olsson, Åström, Lischinsky, "A new model for control of systems with friction", IEEE TAC
//! 40(3), 1995, on the Maxwell-slip model of Lampaert, Al-Bender, Swevers, IEEE TAC 48(11),
//! 2003).
//!
//! `u[k] = PID[k] + F̂[k]`, where F̂ is the force of a Maxwell-slip state advanced once per
//! sample by
//!
//! ```text
//! Δx̂\[k\] = (x_m\[k\] − x_m\[k−1\]) + T · gain · e\[k\]
//! ```
//!
//! the measured increment (the model's pre-sliding memory follows the stage) plus the
//! observer's correction, which moves the model state towards the force the error asks for
//! (Canudas de Wit et al.'s `−k e` term; in pre-rolling it adds integral action of gain
//! `slope · gain`, the form NIASA's integral takes with `gain = 1/τ_d`). With `gain = 0` it is
//! friction feedforward of the same model on the measured drive, bit for bit.

use super::{Compensator, ControlStart, ControlState, Pid, PidCore};
use crate::error::{finite, non_negative, Result};
use crate::friction::{FrictionModel, FrictionState, MaxwellSlip, MaxwellSlipState};

/// Friction observer parameters.
#[derive(Debug, Clone, Copy, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Deserialize))]
pub struct FrictionObserver {
    /// The base PID.
    pub pid: Pid,
    /// The observer's pre-sliding model.
    pub model: MaxwellSlip,
    /// Correction gain \[1/s\]: the error's share of the model's drive per second.
    pub gain: f64,
}

impl Compensator for FrictionObserver {
    type State = FrictionObserverState;

    fn base(&self) -> &Pid {
        &self.pid
    }

    fn check(&self) -> Result<()> {
        self.model.validate()?;
        non_negative("gain", self.gain, "1/s")?;
        finite("gain", self.gain, "1/s").map(|_| ())
    }

    fn wrap(
        &self,
        core: PidCore,
        period: f64,
        start: &ControlStart,
    ) -> Result<FrictionObserverState> {
        Ok(FrictionObserverState {
            core,
            model: self.model.state(start.friction_model)?,
            gain_t: self.gain * period,
            period,
            prev_measured: start.measured,
        })
    }
}

/// Running state of a friction observer.
#[derive(Debug, Clone, Copy)]
pub struct FrictionObserverState {
    core: PidCore,
    model: MaxwellSlipState,
    /// `gain · T` \[-\].
    gain_t: f64,
    period: f64,
    prev_measured: f64,
}

impl ControlState for FrictionObserverState {
    #[inline(always)]
    fn core(&self) -> &PidCore {
        &self.core
    }

    #[inline(always)]
    fn step(&mut self, reference: f64, vff: f64, aff: f64, sff: f64, measured: f64) -> f64 {
        let e = reference - measured;
        let dx = (measured - self.prev_measured) + self.gain_t * e;
        self.prev_measured = measured;
        self.model.advance(dx, self.period);
        let gain_t = self.core.ki_t;
        self.core.step(e, gain_t, vff, aff, sff) + self.model.force()
    }

    #[inline(always)]
    fn model_force(&self) -> f64 {
        self.model.force()
    }
}
