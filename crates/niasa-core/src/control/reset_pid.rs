//! A reset (Clegg-type) integrator: the PID's integral is reset when the error changes sign
//! close to the target.
//!
//! A *crossing* at sample k is `e[k] e[k-1] < 0` with `|e[k]| < band`. At a crossing that the
//! mode lets fire, the integral becomes `I[k] = (1 - fraction) I[k-1]` instead of
//! `I[k-1] + kI T e[k]`; otherwise the base PID runs unchanged. `fraction = 1` is Clegg's full
//! reset, `0 < fraction < 1` the partial reset of PI+CI control (Clegg, 1958; Beker, Hollot,
//! Chait, Han, "Fundamental properties of reset control systems", Automatica 40, 2004). Modes:
//!
//! * [`ResetMode::Every`]: every crossing fires (the law before niasa 0.3);
//! * [`ResetMode::Dwell`]: a crossing fires if at least `dwell` seconds have passed since the
//!   last reset (the first always fires);
//! * [`ResetMode::OncePerMove`]: the end of each move (the reference stops changing,
//!   [`MoveEnd`]) arms the reset, the first crossing after it fires and disarms it until the
//!   next move ends. A crossing during the move or before the run's first move never fires.
//!
//! With `band = 0` it is the base PID bit for bit.

use super::{Compensator, ControlStart, ControlState, MoveEnd, Pid, PidCore};
use crate::error::{non_negative, NiasaError, Result};

crate::choice::choice! {
    /// When a crossing resets the integral.
    #[derive(Debug, Clone, Copy, PartialEq, Eq)]
    pub enum ResetMode for "mode" {
        /// At the first crossing after each move ends.
        OncePerMove = "once_per_move",
        /// At a crossing at least `dwell` seconds after the last reset.
        Dwell = "dwell",
        /// At every crossing.
        Every = "every",
    }
}

/// Reset PID parameters.
#[derive(Debug, Clone, Copy, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Deserialize))]
pub struct ResetPid {
    /// The base PID.
    pub pid: Pid,
    /// Error band inside which a sign change resets the integral \[m\].
    pub band: f64,
    /// Which crossings fire.
    pub mode: ResetMode,
    /// Least time between two resets in [`ResetMode::Dwell`] \[s\].
    pub dwell: f64,
    /// Share of the integral a reset removes \[-\], in \[0, 1\].
    pub fraction: f64,
}

impl ResetPid {
    /// Clegg's law of niasa 0.2: a full reset at every crossing inside `band` \[m\].
    pub fn every(pid: Pid, band: f64) -> Self {
        Self {
            pid,
            band,
            mode: ResetMode::Every,
            dwell: 0.0,
            fraction: 1.0,
        }
    }
}

impl Compensator for ResetPid {
    type State = ResetPidState;

    fn base(&self) -> &Pid {
        &self.pid
    }

    fn check(&self) -> Result<()> {
        non_negative("band", self.band, "m")?;
        non_negative("dwell", self.dwell, "s")?;
        non_negative("fraction", self.fraction, "")?;
        if self.fraction > 1.0 {
            return Err(NiasaError::InvalidParameter {
                name: "fraction",
                value: self.fraction,
                unit: "",
                reason: "must be <= 1 (the share of the integral a reset removes)",
            });
        }
        Ok(())
    }

    fn wrap(&self, core: PidCore, period: f64, _start: &ControlStart) -> Result<ResetPidState> {
        Ok(ResetPidState {
            core,
            band: self.band,
            mode: self.mode,
            dwell: (self.dwell / period).ceil() as usize,
            fraction: self.fraction,
            move_end: MoveEnd::default(),
            armed: false,
            since: None,
        })
    }
}

/// Running state of a reset PID.
#[derive(Debug, Clone, Copy)]
pub struct ResetPidState {
    core: PidCore,
    band: f64,
    mode: ResetMode,
    /// Least samples between resets.
    dwell: usize,
    /// Share of the integral a reset removes.
    fraction: f64,
    move_end: MoveEnd,
    /// Once per move: a reset may fire.
    armed: bool,
    /// Samples since the last reset (None before the first).
    since: Option<usize>,
}

impl ControlState for ResetPidState {
    #[inline(always)]
    fn core(&self) -> &PidCore {
        &self.core
    }

    #[inline(always)]
    fn step(&mut self, reference: f64, vff: f64, aff: f64, sff: f64, measured: f64) -> f64 {
        let e = reference - measured;
        if self.move_end.update(reference) {
            self.armed = true;
        }
        self.since = self.since.map(|n| n + 1);
        let crossed = e * self.core.prev_error < 0.0 && e.abs() < self.band;
        let fires = crossed
            && match self.mode {
                ResetMode::Every => true,
                ResetMode::Dwell => self.since.is_none_or(|n| n >= self.dwell),
                ResetMode::OncePerMove => self.armed,
            };
        if fires {
            self.armed = false;
            self.since = Some(0);
            // x - 1·x is +0 exactly: a full reset leaves I = 0 as Clegg's law does.
            self.core.integral -= self.fraction * self.core.integral;
            self.core.step(e, 0.0, vff, aff, sff)
        } else {
            let gain_t = self.core.ki_t;
            self.core.step(e, gain_t, vff, aff, sff)
        }
    }
}
