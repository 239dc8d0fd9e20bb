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
//! With `band = 0` it is the base PID bit for bit. The per-sample arithmetic is niasa-control's
//! (`niasa_control::reset_pid`).

use niasa_control::{Loop, PidGains, Real, ResetPidParams};

use super::law_state::refused;
use super::{Compensator, ControlStart, Pid};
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
    type Law<T: Real> = ResetPidParams<T>;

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

    fn law<T: Real>(
        &self,
        gains: &PidGains,
        lp: &Loop,
        _start: &ControlStart,
    ) -> Result<ResetPidParams<T>> {
        let mode = match self.mode {
            ResetMode::Every => niasa_control::ResetMode::Every,
            ResetMode::Dwell => niasa_control::ResetMode::Dwell,
            ResetMode::OncePerMove => niasa_control::ResetMode::OncePerMove,
        };
        ResetPidParams::new(gains, lp, self.band, mode, self.dwell, self.fraction).map_err(refused)
    }
}
