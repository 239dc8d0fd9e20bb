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

use niasa_control::{FrictionObserverParams, Loop, PidGains, Real};

use super::law_state::refused;
use super::{Compensator, ControlStart, Pid};
use crate::error::{finite, non_negative, Result};
use crate::friction::{FrictionModel, MaxwellSlip};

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
    type Law<T: Real> = FrictionObserverParams<T>;

    fn base(&self) -> &Pid {
        &self.pid
    }

    fn check(&self) -> Result<()> {
        self.model.validate()?;
        non_negative("gain", self.gain, "1/s")?;
        finite("gain", self.gain, "1/s").map(|_| ())
    }

    fn law<T: Real>(
        &self,
        gains: &PidGains,
        lp: &Loop,
        start: &ControlStart,
    ) -> Result<FrictionObserverParams<T>> {
        self.model.state(start.friction_model)?;
        FrictionObserverParams::new(
            gains,
            lp,
            self.model.stiffness(),
            self.model.slip_force(),
            self.gain,
        )
        .map_err(refused)
    }
}
