//! A hybrid integrator-gain system (HIGS) in place of the PID's linear integrator (Deenen,
//! Heertjes, Heemels, Nijmeijer, "Hybrid integrator design for enhanced tracking in motion
//! control", ACC 2017; van den Eijnden, Heertjes, Heemels, Nijmeijer, "Hybrid integrator-gain
//! systems: a remedy for overshoot limitations in linear control?", IEEE Control Systems
//! Letters 4(4), 2020).
//!
//! The integral term `I` (force units) is the HIGS output. Continuous time: integrator mode
//! `İ = ω_h k_h e` while `(e, I)` stays in the sector `F = {e I ≥ I²/k_h}` (I between 0 and
//! `k_h e`), gain mode `I = k_h e` on its boundary. Discrete form used here (a projection of
//! the forward step onto the sector, which keeps `0 ≤ e[k] I[k] ≤ k_h e[k]²` at every sample):
//!
//! ```text
//! I⁺   = I\[k-1\] + T ω_h k_h e\[k\]                              (integrator mode)
//! I\[k\] = clamp(I⁺, min(0, k_h e\[k\]), max(0, k_h e\[k\]))        when |e\[k\]| < band
//! I\[k\] = I⁺                                                   otherwise (linear integrator)
//! ```
//!
//! then clamped to the amplifier's force limit; the rest of the PID is unchanged. Outside the
//! band the integrator is linear (so a move's tracking error builds the integral as the PID's
//! does). With `band = 0` and `ω_h k_h = kI` it is the base PID bit for bit. The per-sample
//! arithmetic is niasa-control's (`niasa_control::higs`).

use niasa_control::{HigsParams, Loop, PidGains, Real};

use super::law_state::refused;
use super::{Compensator, ControlStart, Pid};
use crate::error::{non_negative, Result};

/// HIGS parameters.
#[derive(Debug, Clone, Copy, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Deserialize))]
pub struct Higs {
    /// The base PID (its `ki` is replaced by `omega_h k_h`).
    pub pid: Pid,
    /// Integrator frequency ω_h \[rad/s\]: the integrator mode's rate is `ω_h k_h`.
    pub omega_h: f64,
    /// Gain k_h \[N/m\] of the gain mode and the sector's slope.
    pub k_h: f64,
    /// Error band inside which the sector holds \[m\].
    pub band: f64,
}

impl Compensator for Higs {
    type Law<T: Real> = HigsParams<T>;

    fn base(&self) -> &Pid {
        &self.pid
    }

    fn check(&self) -> Result<()> {
        non_negative("omega_h", self.omega_h, "rad/s")?;
        non_negative("k_h", self.k_h, "N/m")?;
        non_negative("band", self.band, "m").map(|_| ())
    }

    fn law<T: Real>(
        &self,
        gains: &PidGains,
        lp: &Loop,
        _start: &ControlStart,
    ) -> Result<HigsParams<T>> {
        HigsParams::new(gains, lp, self.omega_h, self.k_h, self.band).map_err(refused)
    }
}
