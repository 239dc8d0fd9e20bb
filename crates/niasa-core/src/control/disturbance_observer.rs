//! A disturbance observer (DOB): the PID's output minus a low-passed estimate of the force the
//! nominal rigid body cannot explain (Ohnishi, Shibata, Murakami, "Motion control for advanced
//! mechatronics", IEEE/ASME Trans. Mechatronics 1(1), 1996).
//!
//! `u[k] = PID[k] - d̂[k]`, `d̂ = Q(z) (m a_meas - u_applied)`, with the nominal mass `mass` and:
//!
//! * `a_meas[k] = (x_m[k] - 2 x_m[k-1] + x_m[k-2]) / T²`, which for piecewise-constant forces is
//!   exactly the mean acceleration over the two intervals before sample k;
//! * `u_applied` the mean of the commands that acted over those two intervals: the outputs of
//!   `d` and `d+1` samples before k-1 (`d` the loop's computational delay) — the applied force
//!   delayed like the plant's (saturation is not modelled);
//! * Q `q_order` cascaded first-order low-passes of corner `bandwidth_hz`, `a = exp(-2π f T)`:
//!   proper, `y[k] = a y[k-1] + (1-a) x[k]` (the bracket of sample k is known at sample k, so
//!   no stage needs to wait), or strictly proper, `y[k] = a y[k-1] + (1-a) x[k-1]` (one sample
//!   of lag per stage: the form before niasa 0.3).
//!
//! The base PID's integral gain is scaled by `integral` \[-\]: 1 keeps it (the form before niasa
//! 0.3), 0 drops it. `Q/(1-Q)` already has a pole at z = 1, so the observer is an integral
//! action of its own; with the PID's integral kept the loop has a double integrator (which is
//! why a DOB is designed around a PD: Kempf & Kobayashi, IEEE TCST 7(5), 1999; Umeno & Hori,
//! IEEE Trans. Ind. Electron. 38(5), 1991).
//!
//! On a friction-free rigid body of mass `mass` with a constant force disturbance d, the
//! bracket is exactly d, so d̂ follows Q's step response whatever the loop does. As
//! `bandwidth_hz → 0` the estimate stays 0 and the law tends to the base PID with its integral
//! gain scaled by `integral`.

use niasa_control::{DisturbanceObserverParams, Loop, PidGains, Real};

use super::law_state::refused;
use super::{Compensator, ControlStart, Pid};
use crate::error::{below_nyquist, non_negative, positive, NiasaError, Result};

/// Longest computational delay the observer's history holds \[samples\].
pub const MAX_DELAY: usize = 16;

/// Most first-order stages Q may have.
pub const MAX_Q_ORDER: usize = 4;

/// Disturbance observer parameters.
#[derive(Debug, Clone, Copy, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Deserialize))]
pub struct DisturbanceObserver {
    /// The base PID.
    pub pid: Pid,
    /// Nominal moving mass \[kg\].
    pub mass: f64,
    /// Corner of each of Q's first-order low-passes \[Hz\].
    pub bandwidth_hz: f64,
    /// Factor on the base PID's integral gain \[-\] (1 keeps it, 0 drops it).
    pub integral: f64,
    /// Number of Q's first-order stages, 1 to [`MAX_Q_ORDER`].
    pub q_order: usize,
    /// Whether each stage is proper (`x[k]` enters `y[k]`) or strictly proper (`x[k-1]`).
    pub proper: bool,
}

impl DisturbanceObserver {
    /// The observer of niasa 0.2: the PID's integral kept, Q two strictly proper stages.
    pub fn strict(pid: Pid, mass: f64, bandwidth_hz: f64) -> Self {
        Self {
            pid,
            mass,
            bandwidth_hz,
            integral: 1.0,
            q_order: 2,
            proper: false,
        }
    }
}

impl Compensator for DisturbanceObserver {
    type Law<T: Real> = DisturbanceObserverParams<T>;

    fn base(&self) -> &Pid {
        &self.pid
    }

    fn check(&self) -> Result<()> {
        positive("mass", self.mass, "kg")?;
        positive("bandwidth_hz", self.bandwidth_hz, "Hz")?;
        non_negative("integral", self.integral, "")?;
        if !(1..=MAX_Q_ORDER).contains(&self.q_order) {
            return Err(NiasaError::Inconsistent {
                name: "q_order",
                reason: format!("{} stages; Q has 1 to {MAX_Q_ORDER}", self.q_order),
            });
        }
        Ok(())
    }

    fn law<T: Real>(
        &self,
        gains: &PidGains,
        lp: &Loop,
        start: &ControlStart,
    ) -> Result<DisturbanceObserverParams<T>> {
        below_nyquist("bandwidth_hz", self.bandwidth_hz, lp.period)?;
        if start.delay > MAX_DELAY {
            return Err(NiasaError::Inconsistent {
                name: "delay_samples",
                reason: format!(
                    "the disturbance observer holds at most {MAX_DELAY} samples of delay, the \
                     stage has {}",
                    start.delay
                ),
            });
        }
        DisturbanceObserverParams::new(
            gains,
            lp,
            self.mass,
            self.bandwidth_hz,
            self.integral,
            self.q_order as u32,
            self.proper,
            start.delay as u32,
        )
        .map_err(refused)
    }
}
