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
//! no force step larger than `A/n`.

use super::{Compensator, ControlStart, ControlState, MoveEnd, Pid, PidCore};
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
    type State = DitherState;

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

    fn wrap(&self, core: PidCore, period: f64, _start: &ControlStart) -> Result<DitherState> {
        below_nyquist("frequency_hz", self.frequency_hz, period)?;
        Ok(DitherState {
            core,
            amplitude: self.amplitude,
            omega_t: 2.0 * std::f64::consts::PI * self.frequency_hz * period,
            off_band: self.off_band,
            hold: (self.off_hold / period).ceil() as usize,
            fade: (self.fade / period).round() as usize,
            move_end: MoveEnd::default(),
            on: false,
            phase: 0,
            inside: 0,
            fading: None,
        })
    }
}

/// Running state of a dithered PID.
#[derive(Debug, Clone, Copy)]
pub struct DitherState {
    core: PidCore,
    amplitude: f64,
    omega_t: f64,
    off_band: f64,
    hold: usize,
    /// Fade-out length \[samples\].
    fade: usize,
    move_end: MoveEnd,
    on: bool,
    phase: usize,
    inside: usize,
    /// Samples into the fade-out, once it has begun.
    fading: Option<usize>,
}

impl DitherState {
    /// Whether the dither is on after this sample's update.
    pub fn is_on(&self) -> bool {
        self.on
    }
}

impl ControlState for DitherState {
    #[inline(always)]
    fn core(&self) -> &PidCore {
        &self.core
    }

    #[inline(always)]
    fn step(&mut self, reference: f64, vff: f64, aff: f64, sff: f64, measured: f64) -> f64 {
        let e = reference - measured;
        if self.move_end.update(reference) {
            self.on = true;
            self.phase = 0;
            self.inside = 0;
            self.fading = None;
        }
        if self.on && self.fading.is_none() {
            self.inside = if e.abs() < self.off_band {
                self.inside + 1
            } else {
                0
            };
            if self.inside >= self.hold.max(1) {
                self.fading = Some(0);
            }
        }
        let envelope = match self.fading {
            Some(n) if n >= self.fade => {
                self.on = false;
                self.fading = None;
                0.0
            }
            Some(n) => {
                self.fading = Some(n + 1);
                1.0 - n as f64 / self.fade as f64
            }
            None => 1.0,
        };
        let gain_t = self.core.ki_t;
        let u = self.core.step(e, gain_t, vff, aff, sff);
        if self.on {
            let d = envelope * self.amplitude * libm::sin(self.omega_t * self.phase as f64);
            self.phase += 1;
            u + d
        } else {
            u
        }
    }
}
