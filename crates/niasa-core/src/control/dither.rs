//! Dither: a sinusoidal force added from the end of each move until the stage is in position.
//!
//! `u[k] = PID[k] + A sin(2π f (k - k_on) T)` while on. The dither switches on at the first
//! sample at which the reference stops changing after it has moved (the end of a move: `r[k] ==
//! r\[k-1\] != r\[k-2\]`), and off once the error has stayed inside `±off_band` for `off_hold`
//! consecutive seconds — then it fades out and stays off until the next move ends. Dither
//! breaks the pre-rolling stiction by keeping the contact in micro-motion (Armstrong-Hélouvry et
//! al., Automatica 30, 1994, section 5.3). With `amplitude = 0` it is the base PID bit for bit.
//!
//! Fade-out: once the off condition holds at sample `k_off`, the amplitude falls linearly,
//! `A (1 - (k - k_off)/n)` for `n = round(fade / T)` samples (`n = 0`: off at once, the form
//! before niasa 0.3), then the dither is off. The envelope is continuous, so switching off adds
//! no force step larger than `A/n`. The per-sample arithmetic is niasa-control's
//! (`niasa_control::dither`).

use niasa_control::{DitherParams, Loop, PidGains, Real};

use super::law_state::refused;
use super::{Compensator, ControlStart, Pid};
use crate::error::{below_nyquist, finite, non_negative, positive, Result};

/// Dither parameters.
#[derive(Debug, Clone, Copy, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Deserialize))]
pub struct Dither {
    /// The base PID.
    pub pid: Pid,
    /// Dither amplitude \[N\].
    pub amplitude: f64,
    /// Dither frequency \[Hz\].
    pub frequency_hz: f64,
    /// In-position band that switches the dither off \[m\].
    pub off_band: f64,
    /// Time the error must stay inside the band \[s\].
    pub off_hold: f64,
    /// Duration of the linear fade-out once the off condition holds \[s\] (0: off at once).
    pub fade: f64,
}

impl Compensator for Dither {
    type Law<T: Real> = DitherParams<T>;

    fn base(&self) -> &Pid {
        &self.pid
    }

    fn check(&self) -> Result<()> {
        finite("amplitude", self.amplitude, "N")?;
        positive("frequency_hz", self.frequency_hz, "Hz")?;
        non_negative("off_band", self.off_band, "m")?;
        non_negative("off_hold", self.off_hold, "s")?;
        non_negative("fade", self.fade, "s").map(|_| ())
    }

    fn law<T: Real>(
        &self,
        gains: &PidGains,
        lp: &Loop,
        _start: &ControlStart,
    ) -> Result<DitherParams<T>> {
        below_nyquist("frequency_hz", self.frequency_hz, lp.period)?;
        DitherParams::new(
            gains,
            lp,
            self.amplitude,
            self.frequency_hz,
            self.off_band,
            self.off_hold,
            self.fade,
        )
        .map_err(refused)
    }
}
