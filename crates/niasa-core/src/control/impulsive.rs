//! Impulsive (pulse) control for the last nanometres: fixed-width force pulses on top of the
//! base PID once a move has ended (after the pulse-width control of Yang and Tomizuka, "Adaptive
//! pulse width control for precise positioning under the influence of stiction and Coulomb
//! friction", ASME J. Dyn. Sys., Meas., Control 110(3), 1988, which fires pulses inside an
//! error band; here the width is fixed and the height is sized to the pre-rolling stiffness).
//!
//! Discrete form, period T, `e[k] = r[k] - x_m[k]` \[m\], `n = round(pulse_width / T)` ≥ 1
//! samples of pulse and `n_rest = round(rest / T)` samples of rest:
//!
//! ```text
//! u[k] = PID[k] + p[k]
//! a pulse fires at sample k_f when: the law is armed, no pulse or rest is running,
//!                                   |e[k_f]| < band and stiffness · e[k_f] ≠ 0
//! p[k] = stiffness · e[k_f]   [N]   for k_f ≤ k < k_f + n, 0 otherwise
//! ```
//!
//! The next pulse may fire at `k_f + n + n_rest` at the earliest. The law arms at the sample a
//! move ends (`r[k] == r[k-1] != r[k-2]`, [`super::MoveEnd`]) and disarms, cutting a running
//! pulse, at the first sample the reference changes again, so no pulse fires during a move. The
//! base PID runs unchanged throughout (its integral keeps the force that holds the friction).
//! `stiffness` \[N/m\] is the pulse height per metre of error; the default rule (Python
//! `ImpulsiveControl.default`) sizes it to the pre-rolling contact. With `band = 0` or
//! `stiffness = 0` no pulse fires and the law is the base PID bit for bit.

use super::{Compensator, ControlStart, ControlState, MoveEnd, Pid, PidCore};
use crate::error::{finite, non_negative, positive, NiasaError, Result};

/// Impulsive-control parameters.
#[derive(Debug, Clone, Copy, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Deserialize))]
pub struct ImpulsiveControl {
    /// The base PID.
    pub pid: Pid,
    /// Error band inside which pulses fire \[m\].
    pub band: f64,
    /// Width of each pulse \[s\] (rounded to whole control samples, at least one).
    pub pulse_width: f64,
    /// Pulse height per metre of the error at the firing sample \[N/m\].
    pub stiffness: f64,
    /// Time after a pulse ends before the next may fire \[s\] (rounded to whole samples).
    pub rest: f64,
}

impl Compensator for ImpulsiveControl {
    type State = ImpulsiveState;

    fn base(&self) -> &Pid {
        &self.pid
    }

    fn check(&self) -> Result<()> {
        non_negative("band", self.band, "m")?;
        positive("pulse_width", self.pulse_width, "s")?;
        non_negative("stiffness", self.stiffness, "N/m")?;
        finite("stiffness", self.stiffness, "N/m")?;
        non_negative("rest", self.rest, "s").map(|_| ())
    }

    fn wrap(&self, core: PidCore, period: f64, _start: &ControlStart) -> Result<ImpulsiveState> {
        let width = (self.pulse_width / period).round();
        if width < 1.0 {
            return Err(NiasaError::InvalidParameter {
                name: "pulse_width",
                value: self.pulse_width,
                unit: "s",
                reason: "must last at least one control sample (≥ half the control period)",
            });
        }
        Ok(ImpulsiveState {
            core,
            band: self.band,
            stiffness: self.stiffness,
            width: width as usize,
            rest: (self.rest / period).round() as usize,
            move_end: MoveEnd::default(),
            previous: f64::NAN,
            armed: false,
            height: 0.0,
            applied: 0.0,
            left: 0,
            resting: 0,
        })
    }
}

/// Running state of an impulsive controller.
#[derive(Debug, Clone, Copy)]
pub struct ImpulsiveState {
    core: PidCore,
    band: f64,
    stiffness: f64,
    /// Pulse length n \[samples\].
    width: usize,
    /// Rest after a pulse \[samples\].
    rest: usize,
    move_end: MoveEnd,
    /// The previous sample's reference \[m\] (NaN at the first sample).
    previous: f64,
    armed: bool,
    /// Height of the running (or last) pulse \[N\].
    height: f64,
    /// Pulse force added at the last sample \[N\] (0 between pulses).
    applied: f64,
    /// Samples of the running pulse still to apply, this one included.
    left: usize,
    /// Samples of rest still to wait.
    resting: usize,
}

impl ImpulsiveState {
    /// The pulse force \[N\] added at the last sample (0 between pulses).
    pub fn pulse(&self) -> f64 {
        self.applied
    }
}

impl ControlState for ImpulsiveState {
    #[inline(always)]
    fn core(&self) -> &PidCore {
        &self.core
    }

    #[inline(always)]
    fn step(&mut self, reference: f64, vff: f64, aff: f64, sff: f64, measured: f64) -> f64 {
        let e = reference - measured;
        if reference != self.previous && !self.previous.is_nan() {
            // The reference moves: disarm and cut a running pulse.
            self.armed = false;
            self.left = 0;
            self.resting = 0;
        }
        self.previous = reference;
        if self.move_end.update(reference) {
            self.armed = true;
        }
        self.applied = 0.0;
        if self.left > 0 {
            self.applied = self.height;
            self.left -= 1;
        } else if self.resting > 0 {
            self.resting -= 1;
        } else if self.armed && e.abs() < self.band && self.stiffness * e != 0.0 {
            self.height = self.stiffness * e;
            self.applied = self.height;
            self.left = self.width - 1;
        }
        if self.applied != 0.0 && self.left == 0 {
            // The pulse's last sample: the rest starts at the next one.
            self.resting = self.rest;
        }
        let gain_t = self.core.ki_t;
        let u = self.core.step(e, gain_t, vff, aff, sff);
        if self.applied != 0.0 {
            u + self.applied
        } else {
            u
        }
    }
}
