//! NPID: a PID whose integral gain rises as the error shrinks inside a band (the nonlinear PID
//! of Armstrong, Neevel, Kusik, "New results in NPID control: tracking, integral control,
//! friction compensation and experimental results", IEEE TCST 9(2), 2001).
//!
//! `I[k] = I[k-1] + T kI g(e[k]) e[k]` with the gain schedule
//! `g(e) = 1 + (gain - 1) · max(0, 1 - |e|/band)`: `gain` at zero error, falling linearly to 1
//! at `|e| = band` and 1 outside. Unlike the variable-gain integral (a switch), the schedule is
//! continuous in e, so a noisy error near the band edge does not toggle the integral rate; like
//! it, the law needs no friction model and never changes the integral itself, only its rate.
//! With `gain = 1` or `band = 0` it is the base PID bit for bit.

use super::{Compensator, ControlStart, ControlState, Pid, PidCore};
use crate::error::{non_negative, Result};

/// NPID parameters.
#[derive(Debug, Clone, Copy, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Deserialize))]
pub struct Npid {
    /// The base PID.
    pub pid: Pid,
    /// Error band of the raised integral gain \[m\].
    pub band: f64,
    /// Factor on kI at zero error \[-\].
    pub gain: f64,
}

impl Compensator for Npid {
    type State = NpidState;

    fn base(&self) -> &Pid {
        &self.pid
    }

    fn check(&self) -> Result<()> {
        non_negative("band", self.band, "m")?;
        non_negative("gain", self.gain, "").map(|_| ())
    }

    fn wrap(&self, core: PidCore, _period: f64, _start: &ControlStart) -> Result<NpidState> {
        Ok(NpidState {
            extra_t: core.ki_t * (self.gain - 1.0),
            band: self.band,
            core,
        })
    }
}

/// Running state of an NPID.
#[derive(Debug, Clone, Copy)]
pub struct NpidState {
    core: PidCore,
    /// `(gain - 1) kI T` \[N/m\].
    extra_t: f64,
    band: f64,
}

impl ControlState for NpidState {
    #[inline(always)]
    fn core(&self) -> &PidCore {
        &self.core
    }

    #[inline(always)]
    fn step(&mut self, reference: f64, vff: f64, aff: f64, sff: f64, measured: f64) -> f64 {
        let e = reference - measured;
        let gain_t = if e.abs() < self.band {
            self.core.ki_t + self.extra_t * (1.0 - e.abs() / self.band)
        } else {
            self.core.ki_t
        };
        self.core.step(e, gain_t, vff, aff, sff)
    }
}
