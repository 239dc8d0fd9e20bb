//! Impulsive (pulse) control: fixed-width force pulses on top of the base PID once a move has
//! ended (niasa-core's `control/impulsive.rs` documents the law and its source; this is its
//! per-sample arithmetic, operation for operation).
//!
//! `u[k] = PID[k] + p[k]`: a pulse fires at sample `k_f` when the law is armed, no pulse or
//! rest is running, `|e[k_f]| < band` and `stiffness · e[k_f] ≠ 0`; `p[k] = stiffness · e[k_f]`
//! (N) for `k_f ≤ k < k_f + width`, then `rest` samples without a pulse. The law arms at the
//! sample a move ends and disarms, cutting a running pulse, when the reference changes again.

use crate::error::{non_negative, positive, samples, InvalidParameter, Result};
use crate::input::{Measurement, Sensor};
use crate::move_end::MoveEnd;
use crate::pid::{Loop, PidCore, PidGains, PidParams};
use crate::{Law, Real, Start};

/// Impulsive-control coefficients.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
#[repr(C)]
pub struct ImpulsiveParams<T> {
    /// The base PID.
    pub pid: PidParams<T>,
    /// Error band inside which pulses fire (m).
    pub band: T,
    /// Pulse height per metre of the error at the firing sample [N/m].
    pub stiffness: T,
    /// Pulse length (samples) (≥ 1).
    pub width: u32,
    /// Rest after a pulse (samples).
    pub rest: u32,
}

/// Impulsive-control state.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
#[repr(C)]
pub struct ImpulsiveState<T> {
    /// The encoder's memory.
    pub sensor: Sensor<T>,
    /// The PID's state.
    pub pid: PidCore<T>,
    /// End-of-move detector.
    pub move_end: MoveEnd,
    /// The previous sample's reference key (NaN at the first sample).
    pub previous: f64,
    /// Height of the running (or last) pulse (N).
    pub height: T,
    /// Pulse force added at the last sample (N) (0 between pulses).
    pub applied: T,
    /// Samples of the running pulse still to apply, this one included.
    pub left: u32,
    /// Samples of rest still to wait.
    pub resting: u32,
    /// Whether a move has ended and the reference has not changed since.
    pub armed: bool,
}

impl<T: Real> ImpulsiveParams<T> {
    /// Pulses of `pulse_width` (s) (rounded to whole samples, at least one), height
    /// `stiffness` [N/m] times the error, inside `band` (m), `rest` (s) apart.
    pub fn new(
        gains: &PidGains,
        lp: &Loop,
        band: f64,
        pulse_width: f64,
        stiffness: f64,
        rest: f64,
    ) -> Result<Self> {
        let pid = PidParams::new(gains, lp)?;
        non_negative("band", band, "m")?;
        positive("pulse_width", pulse_width, "s")?;
        non_negative("stiffness", stiffness, "N/m")?;
        non_negative("rest", rest, "s")?;
        let width = libm::round(pulse_width / lp.period);
        if width < 1.0 {
            return Err(InvalidParameter {
                name: "pulse_width",
                value: f64::NAN,
                unit: "s",
                reason: "must last at least one control sample (≥ half the control period)",
            });
        }
        Ok(Self {
            pid,
            band: T::from_f64(band),
            stiffness: T::from_f64(stiffness),
            width: samples("pulse_width", pulse_width, width)?,
            rest: samples("rest", rest, libm::round(rest / lp.period))?,
        })
    }

    /// The pulse force (N) added at the last sample of `state` (0 between pulses).
    pub fn pulse(&self, state: &ImpulsiveState<T>) -> T {
        state.applied
    }
}

impl<T: Real> Law<T> for ImpulsiveParams<T> {
    law_parts!(ImpulsiveState);

    fn start(&self, start: &Start<T>) -> Result<ImpulsiveState<T>> {
        start.validate()?;
        Ok(ImpulsiveState {
            sensor: start.sensor(self.pid.resolution),
            pid: self.pid.core(start),
            move_end: MoveEnd::default(),
            previous: f64::NAN,
            ..ImpulsiveState::default()
        })
    }

    #[inline(always)]
    fn step(&self, s: &mut ImpulsiveState<T>, m: &Measurement<T>, vff: T, aff: T, sff: T) -> T {
        let e = m.error;
        let key = m.reference_key;
        if key != s.previous && !s.previous.is_nan() {
            // The reference moves: disarm and cut a running pulse.
            s.armed = false;
            s.left = 0;
            s.resting = 0;
        }
        s.previous = key;
        if s.move_end.update(key) {
            s.armed = true;
        }
        s.applied = T::ZERO;
        if s.left > 0 {
            s.applied = s.height;
            s.left -= 1;
        } else if s.resting > 0 {
            s.resting -= 1;
        } else if s.armed && e.abs() < self.band && self.stiffness * e != T::ZERO {
            s.height = self.stiffness * e;
            s.applied = s.height;
            s.left = self.width.max(1) - 1;
        }
        if s.applied != T::ZERO && s.left == 0 {
            // The pulse's last sample: the rest starts at the next one.
            s.resting = self.rest;
        }
        let u = self.pid.step(&mut s.pid, e, self.pid.ki_t, vff, aff, sff);
        if s.applied != T::ZERO {
            u + s.applied
        } else {
            u
        }
    }
}
