//! NPID: a PID whose integral gain rises as the error shrinks inside a band (the nonlinear PID
//! of Armstrong, Neevel, Kusik, "New results in NPID control: tracking, integral control,
//! friction compensation and experimental results", IEEE TCST 9(2), 2001).
//!
//! `I[k] = I[k-1] + T kI g(e[k]) e[k]` with the gain schedule
//! `g(e) = 1 + (gain - 1) · max(0, 1 - |e|/band)`: `gain` at zero error, falling linearly to 1
//! at `|e| = band` and 1 outside. Unlike the variable-gain integral (a switch), the schedule is
//! continuous in e, so a noisy error near the band edge does not toggle the integral rate; like
//! it, the law needs no friction model and never changes the integral itself, only its rate.
//! With `gain = 1` or `band = 0` it is the base PID bit for bit. The per-sample arithmetic is
//! niasa-control's (`niasa_control::npid`).

use niasa_control::variable_gain::check_band_gain;
use niasa_control::{Loop, NpidParams, PidGains, Real};

use super::law_state::refused;
use super::{Compensator, ControlStart, Pid};
use crate::error::Result;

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
    type Law<T: Real> = NpidParams<T>;

    fn base(&self) -> &Pid {
        &self.pid
    }

    fn check(&self) -> Result<()> {
        Ok(check_band_gain(self.band, self.gain)?)
    }

    fn law<T: Real>(
        &self,
        gains: &PidGains,
        lp: &Loop,
        _start: &ControlStart,
    ) -> Result<NpidParams<T>> {
        NpidParams::new(gains, lp, self.band, self.gain).map_err(refused)
    }
}
