//! A variable-gain integral: the integral gain is `gain · kI` while the error is inside a band,
//! `kI` outside.
//!
//! `I[k] = I[k-1] + T kI g(e[k]) e[k]` with `g = gain` for `|e[k]| < band`, 1 otherwise. The
//! switch changes only the rate at which the integral accumulates, never the integral itself,
//! so the output has no bump when it switches (the integral is continuous; only its slope
//! jumps). A classic settling aid for stages with friction (e.g. Armstrong-Hélouvry, Dupont,
//! Canudas de Wit, "A survey of models, analysis tools and compensation methods for the control
//! of machines with friction", Automatica 30, 1994, section 5). With `gain = 1` or `band = 0`
//! it is the base PID bit for bit.

use super::{Compensator, ControlStart, ControlState, Pid, PidCore};
use crate::error::{non_negative, Result};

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
    type State = VariableGainState;

    fn base(&self) -> &Pid {
        &self.pid
    }

    fn check(&self) -> Result<()> {
        non_negative("band", self.band, "m")?;
        non_negative("gain", self.gain, "").map(|_| ())
    }

    fn wrap(
        &self,
        core: PidCore,
        _period: f64,
        _start: &ControlStart,
    ) -> Result<VariableGainState> {
        Ok(VariableGainState {
            inside_t: core.ki_t * self.gain,
            band: self.band,
            core,
        })
    }
}

/// Running state of a variable-gain integral PID.
#[derive(Debug, Clone, Copy)]
pub struct VariableGainState {
    core: PidCore,
    inside_t: f64,
    band: f64,
}

impl ControlState for VariableGainState {
    #[inline(always)]
    fn core(&self) -> &PidCore {
        &self.core
    }

    #[inline(always)]
    fn step(&mut self, reference: f64, vff: f64, aff: f64, sff: f64, measured: f64) -> f64 {
        let e = reference - measured;
        let gain_t = if e.abs() < self.band {
            self.inside_t
        } else {
            self.core.ki_t
        };
        self.core.step(e, gain_t, vff, aff, sff)
    }
}
