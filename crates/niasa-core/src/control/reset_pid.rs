//! A reset (Clegg-type) integrator: the PID's integral is set to zero when the error changes
//! sign close to the target.
//!
//! At sample k, if `e[k]` and `e[k-1]` have opposite signs and `|e[k]| < band`, the integral
//! becomes `I[k] = 0` instead of `I[k-1] + kI T e[k]`; otherwise the base PID runs unchanged
//! (Clegg, 1958; Beker, Hollot, Chait, Han, "Fundamental properties of reset control systems",
//! Automatica 40, 2004). With `band = 0` it is the base PID bit for bit.

use super::{ControlLaw, ControlStart, ControlState, Pid, PidCore};
use crate::error::{non_negative, Result};

/// Reset PID parameters.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ResetPid {
    /// The base PID.
    pub pid: Pid,
    /// Error band inside which a sign change resets the integral [m].
    pub band: f64,
}

impl ControlLaw for ResetPid {
    type State = ResetPidState;

    fn validate(&self) -> Result<()> {
        self.pid.validate()?;
        non_negative("band", self.band, "m").map(|_| ())
    }

    fn pid(&self) -> &Pid {
        &self.pid
    }

    fn start(&self, period: f64, force_limit: f64, start: &ControlStart) -> Result<ResetPidState> {
        self.validate()?;
        Ok(ResetPidState {
            core: PidCore::new(&self.pid, period, force_limit, start)?,
            band: self.band,
        })
    }
}

/// Running state of a reset PID.
#[derive(Debug, Clone, Copy)]
pub struct ResetPidState {
    core: PidCore,
    band: f64,
}

impl ControlState for ResetPidState {
    #[inline(always)]
    fn core(&self) -> &PidCore {
        &self.core
    }

    #[inline(always)]
    fn step(&mut self, reference: f64, vff: f64, aff: f64, measured: f64) -> f64 {
        let e = reference - measured;
        let crossed = e * self.core.prev_error < 0.0 && e.abs() < self.band;
        if crossed {
            self.core.integral = 0.0;
            self.core.step(e, 0.0, vff, aff)
        } else {
            let gain_t = self.core.ki_t;
            self.core.step(e, gain_t, vff, aff)
        }
    }
}
