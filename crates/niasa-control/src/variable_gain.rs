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
        let (pid, ki_t) = banded(gains, lp, band, gain)?;
        Ok(Self {
            pid,
            inside_t: T::from_f64(ki_t * gain),
            band: T::from_f64(band),
        })
    }
}

/// Checks the error band `band` (m) and the factor `gain` [-] on kI of a law that schedules
/// its integral gain inside a band (the variable-gain integral, NPID).
pub fn check_band_gain(band: f64, gain: f64) -> Result<()> {
    non_negative("band", band, "m")?;
    non_negative("gain", gain, "")?;
    Ok(())
}

/// The base PID in `T` and its `kI T` [N/m] in f64 of a law that schedules its integral gain
/// inside the band `band` (m) with factor `gain` [-], all checked (the base PID first).
pub(crate) fn banded<T: Real>(
    gains: &PidGains,
    lp: &Loop,
    band: f64,
    gain: f64,
) -> Result<(PidParams<T>, f64)> {
    let ki_t = PidParams::<f64>::new(gains, lp)?.ki_t;
    check_band_gain(band, gain)?;
    Ok((PidParams::new(gains, lp)?, ki_t))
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
