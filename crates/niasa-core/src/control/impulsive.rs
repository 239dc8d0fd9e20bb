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
//! `stiffness = 0` no pulse fires and the law is the base PID bit for bit. The per-sample
//! arithmetic is niasa-control's (`niasa_control::impulsive`).

use niasa_control::{ImpulsiveParams, Loop, PidGains, Real};

use super::law_state::refused;
use super::{Compensator, ControlStart, Pid};
use crate::error::{non_negative, positive, NiasaError, Result};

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
    type Law<T: Real> = ImpulsiveParams<T>;

    fn base(&self) -> &Pid {
        &self.pid
    }

    fn check(&self) -> Result<()> {
        non_negative("band", self.band, "m")?;
        positive("pulse_width", self.pulse_width, "s")?;
        non_negative("stiffness", self.stiffness, "N/m")?;
        non_negative("rest", self.rest, "s").map(|_| ())
    }

    fn law<T: Real>(
        &self,
        gains: &PidGains,
        lp: &Loop,
        _start: &ControlStart,
    ) -> Result<ImpulsiveParams<T>> {
        if (self.pulse_width / lp.period).round() < 1.0 {
            return Err(NiasaError::InvalidParameter {
                name: "pulse_width",
                value: self.pulse_width,
                unit: "s",
                reason: "must last at least one control sample (≥ half the control period)",
            });
        }
        ImpulsiveParams::new(
            gains,
            lp,
            self.band,
            self.pulse_width,
            self.stiffness,
            self.rest,
        )
        .map_err(refused)
    }
}
