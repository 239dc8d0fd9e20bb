//! A variable-gain integral: `kI · gain` while `|e| < band`, `kI` outside (niasa-core's
//! `control/variable_gain.rs`).

use crate::error::{non_negative, Result};
use crate::input::Measurement;
use crate::pid::{Loop, PidGains, PidParams, PidState};
use crate::{Law, Real};

/// Variable-gain integral coefficients.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
#[repr(C)]
pub struct VariableGainParams<T> {
    /// The base PID.
    pub pid: PidParams<T>,
    /// `kI T gain` [N/m], the integral gain inside the band.
    pub inside_t: T,
    /// Error band (m).
    pub band: T,
}

/// Variable-gain integral state: a PID's.
pub type VariableGainState<T> = PidState<T>;

impl<T: Real> VariableGainParams<T> {
    /// Integral gain `gain` [-] × kI inside the error band `band` (m).
    pub fn new(gains: &PidGains, lp: &Loop, band: f64, gain: f64) -> Result<Self> {
        let pid = PidParams::<f64>::new(gains, lp)?;
        non_negative("band", band, "m")?;
        non_negative("gain", gain, "")?;
        Ok(Self {
            pid: PidParams::new(gains, lp)?,
            inside_t: T::from_f64(pid.ki_t * gain),
            band: T::from_f64(band),
        })
    }
}

impl<T: Real> Law<T> for VariableGainParams<T> {
    law_parts!(PidState, start);

    #[inline(always)]
    fn step(&self, s: &mut PidState<T>, m: &Measurement<T>, vff: T, aff: T, sff: T) -> T {
        let e = m.error;
        let gain_t = if e.abs() < self.band {
            self.inside_t
        } else {
            self.pid.ki_t
        };
        self.pid.step(&mut s.pid, e, gain_t, vff, aff, sff)
    }
}
