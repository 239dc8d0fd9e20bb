//! A reset (Clegg-type) integrator: at a crossing `e[k] e[k-1] < 0` with `|e[k]| < band` that
//! the mode lets fire, `I[k] = (1 - fraction) I[k-1]` (niasa-core's `control/reset_pid.rs`).

use crate::error::{non_negative, samples, InvalidParameter, Result};
use crate::input::{Measurement, Sensor};
use crate::move_end::MoveEnd;
use crate::pid::{Loop, PidCore, PidGains, PidParams};
use crate::{Law, Real, Start};

/// Which crossings reset the integral. A `uint32_t` in C (not a C enum, whose size the ARM
/// EABI's short enums change: one byte on a Cortex-M, four on the host), so that
/// [`ResetPidParams`]'s layout is the same on the host and on a drive.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
#[repr(u32)]
pub enum ResetMode {
    /// Every crossing.
    #[default]
    Every = 0,
    /// A crossing at least `dwell` after the last reset.
    Dwell = 1,
    /// The first crossing after each move ends.
    OncePerMove = 2,
}

// Four bytes on every target (the no_std build for thumbv7em-none-eabihf fails otherwise).
const _: () = assert!(core::mem::size_of::<ResetMode>() == 4);

/// Reset PID coefficients.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
#[repr(C)]
pub struct ResetPidParams<T> {
    /// The base PID.
    pub pid: PidParams<T>,
    /// Error band (m).
    pub band: T,
    /// Share of the integral a reset removes [-].
    pub fraction: T,
    /// Least samples between resets ([`ResetMode::Dwell`]).
    pub dwell: u32,
    /// Which crossings fire.
    pub mode: ResetMode,
}

/// Reset PID state.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
#[repr(C)]
pub struct ResetPidState<T> {
    /// The encoder's memory.
    pub sensor: Sensor<T>,
    /// The PID's state.
    pub pid: PidCore<T>,
    /// End-of-move detector.
    pub move_end: MoveEnd,
    /// Samples since the last reset (meaningful once `has_reset`).
    pub since: u32,
    /// Whether a reset has fired.
    pub has_reset: bool,
    /// Once per move: a reset may fire.
    pub armed: bool,
}

impl<T: Real> ResetPidParams<T> {
    /// Band `band` (m), mode, least time `dwell` (s) between resets, `fraction` [-] in [0, 1].
    pub fn new(
        gains: &PidGains,
        lp: &Loop,
        band: f64,
        mode: ResetMode,
        dwell: f64,
        fraction: f64,
    ) -> Result<Self> {
        let pid = PidParams::new(gains, lp)?;
        non_negative("band", band, "m")?;
        non_negative("dwell", dwell, "s")?;
        non_negative("fraction", fraction, "")?;
        if fraction > 1.0 {
            return Err(InvalidParameter {
                name: "fraction",
                value: f64::NAN,
                unit: "",
                reason: "must be <= 1 (the share of the integral a reset removes)",
            });
        }
        let dwell = samples("dwell", dwell, libm::ceil(dwell / lp.period))?;
        Ok(Self {
            pid,
            band: T::from_f64(band),
            fraction: T::from_f64(fraction),
            dwell,
            mode,
        })
    }
}

impl<T: Real> Law<T> for ResetPidParams<T> {
    law_parts!(ResetPidState);

    fn start(&self, start: &Start<T>) -> Result<ResetPidState<T>> {
        start.validate()?;
        Ok(ResetPidState {
            sensor: start.sensor(self.pid.resolution),
            pid: self.pid.core(start),
            move_end: MoveEnd::default(),
            since: 0,
            has_reset: false,
            armed: false,
        })
    }

    #[inline(always)]
    fn step(&self, s: &mut ResetPidState<T>, m: &Measurement<T>, vff: T, aff: T, sff: T) -> T {
        let e = m.error;
        if s.move_end.update(m.reference_key) {
            s.armed = true;
        }
        s.since = s.since.saturating_add(1);
        let crossed = e * s.pid.prev_error < T::ZERO && e.abs() < self.band;
        let fires = crossed
            && match self.mode {
                ResetMode::Every => true,
                ResetMode::Dwell => !s.has_reset || s.since >= self.dwell,
                ResetMode::OncePerMove => s.armed,
            };
        if fires {
            s.armed = false;
            s.has_reset = true;
            s.since = 0;
            // x - 1·x is +0 exactly: a full reset leaves I = 0 as Clegg's law does.
            s.pid.integral = s.pid.integral - self.fraction * s.pid.integral;
            self.pid.step(&mut s.pid, e, T::ZERO, vff, aff, sff)
        } else {
            self.pid.step(&mut s.pid, e, self.pid.ki_t, vff, aff, sff)
        }
    }
}
