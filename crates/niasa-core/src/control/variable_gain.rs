//! A variable-gain integral: the integral gain is `gain · kI` while the error is inside a band,
//! `kI` outside.
//!
//! `I[k] = I[k-1] + T kI g(e[k]) e[k]` with `g = gain` for `|e[k]| < band`, 1 otherwise. The
//! switch changes only the rate at which the integral accumulates, never the integral itself,
//! so the output has no bump when it switches (the integral is continuous; only its slope
//! jumps). A classic settling aid for stages with friction (e.g. Armstrong-Hélouvry, Dupont,
//! Canudas de Wit, "A survey of models, analysis tools and compensation methods for the control
//! of machines with friction", Automatica 30, 1994, section 5). With `gain = 1` or `band = 0`
//! it is the base PID bit for bit. The per-sample arithmetic is niasa-control's
//! (`niasa_control::variable_gain`).

use niasa_control::variable_gain::check_band_gain;
use niasa_control::{Loop, PidGains, Real, VariableGainParams};

use super::law_state::refused;
use super::{Compensator, ControlStart, Pid};
use crate::error::Result;

/// Variable-gain integral parameters.
#[derive(Debug, Clone, Copy, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Deserialize))]
pub struct VariableGainIntegral {
    /// The base PID.
    pub pid: Pid,
    /// Error band inside which the integral gain is scaled \[m\].
    pub band: f64,
    /// Factor on kI inside the band \[-\].
    pub gain: f64,
}

impl Compensator for VariableGainIntegral {
    type Law<T: Real> = VariableGainParams<T>;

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
    ) -> Result<VariableGainParams<T>> {
        VariableGainParams::new(gains, lp, self.band, self.gain).map_err(refused)
    }
}
