//! A hybrid integrator-gain system (HIGS) for the integrator: inside `|e| < band` the forward
//! step `I + ω_h k_h T e` is projected onto `[min(0, k_h e), max(0, k_h e)]` (niasa-core's
//! `control/higs.rs`).

use crate::error::{non_negative, Result};
use crate::input::Measurement;
use crate::pid::{Loop, PidGains, PidParams, PidState};
use crate::{Law, Real};

/// HIGS coefficients.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
#[repr(C)]
pub struct HigsParams<T> {
    /// The base PID (its `ki_t` unused: the rate is `rate_t`).
    pub pid: PidParams<T>,
    /// `ω_h k_h T` [N/m].
    pub rate_t: T,
    /// Gain-mode gain k_h [N/m].
    pub k_h: T,
    /// Error band (m).
    pub band: T,
}

/// HIGS state: a PID's.
pub type HigsState<T> = PidState<T>;

impl<T: Real> HigsParams<T> {
    /// Integrator frequency `omega_h` [rad/s], gain `k_h` [N/m], band `band` (m).
    pub fn new(gains: &PidGains, lp: &Loop, omega_h: f64, k_h: f64, band: f64) -> Result<Self> {
        let pid = PidParams::new(gains, lp)?;
        non_negative("omega_h", omega_h, "rad/s")?;
        non_negative("k_h", k_h, "N/m")?;
        non_negative("band", band, "m")?;
        Ok(Self {
            pid,
            rate_t: T::from_f64(omega_h * k_h * lp.period),
            k_h: T::from_f64(k_h),
            band: T::from_f64(band),
        })
    }
}

impl<T: Real> Law<T> for HigsParams<T> {
    law_parts!(PidState, start);

    #[inline(always)]
    fn step(&self, s: &mut PidState<T>, m: &Measurement<T>, vff: T, aff: T, sff: T) -> T {
        let e = m.error;
        if e.abs() < self.band {
            let forward = s.pid.integral + self.rate_t * e;
            let edge = self.k_h * e;
            s.pid.integral = forward.clamp(edge.min(T::ZERO), edge.max(T::ZERO));
            self.pid.step(&mut s.pid, e, T::ZERO, vff, aff, sff)
        } else {
            self.pid.step(&mut s.pid, e, self.rate_t, vff, aff, sff)
        }
    }
}
