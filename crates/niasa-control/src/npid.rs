//! NPID: the integral gain raised inside a band, `g(e) = 1 + (gain - 1) max(0, 1 - |e|/band)`
//! (niasa-core's `control/npid.rs`).

use crate::error::Result;
use crate::input::Measurement;
use crate::pid::{Loop, PidGains, PidParams, PidState};
use crate::variable_gain::banded;
use crate::{Law, Real};

/// NPID coefficients.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
#[repr(C)]
pub struct NpidParams<T> {
    /// The base PID.
    pub pid: PidParams<T>,
    /// `(gain - 1) kI T` [N/m].
    pub extra_t: T,
    /// Error band (m).
    pub band: T,
}

/// NPID state: a PID's.
pub type NpidState<T> = PidState<T>;

impl<T: Real> NpidParams<T> {
    /// Factor `gain` [-] on kI at zero error, falling to 1 at `|e| = band` (m).
    pub fn new(gains: &PidGains, lp: &Loop, band: f64, gain: f64) -> Result<Self> {
        let (pid, ki_t) = banded(gains, lp, band, gain)?;
        Ok(Self {
            pid,
            extra_t: T::from_f64(ki_t * (gain - 1.0)),
            band: T::from_f64(band),
        })
    }
}

impl<T: Real> Law<T> for NpidParams<T> {
    law_parts!(PidState, start);

    #[inline(always)]
    fn step(&self, s: &mut PidState<T>, m: &Measurement<T>, vff: T, aff: T, sff: T) -> T {
        let e = m.error;
        let gain_t = if e.abs() < self.band {
            self.pid.ki_t + self.extra_t * (T::ONE - e.abs() / self.band)
        } else {
            self.pid.ki_t
        };
        self.pid.step(&mut s.pid, e, gain_t, vff, aff, sff)
    }
}
