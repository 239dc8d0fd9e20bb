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

use super::{Compensator, ControlStart, ControlState, Pid, PidCore};
use crate::error::{below_nyquist, non_negative, positive, NiasaError, Result};
use crate::exp::exp;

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
    type State = DisturbanceObserverState;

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

    fn wrap(
        &self,
        core: PidCore,
        period: f64,
        start: &ControlStart,
    ) -> Result<DisturbanceObserverState> {
        below_nyquist("bandwidth_hz", self.bandwidth_hz, period)?;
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
        Ok(DisturbanceObserverState {
            a: exp(-2.0 * std::f64::consts::PI * self.bandwidth_hz * period),
            m_t2: self.mass / (period * period),
            x: [start.measured; 3],
            outputs: [core.integral; MAX_DELAY + 2],
            head: 0,
            delay: start.delay,
            q: [0.0; MAX_Q_ORDER],
            order: self.q_order,
            proper: self.proper,
            input: 0.0,
            ki_t: core.ki_t * self.integral,
            core,
            samples: 0,
        })
    }
}

/// Running state of a disturbance observer.
#[derive(Debug, Clone, Copy)]
pub struct DisturbanceObserverState {
    core: PidCore,
    a: f64,
    m_t2: f64,
    /// Measured positions at k, k-1, k-2 \[m\].
    x: [f64; 3],
    /// Ring buffer of past outputs \[N\], newest at `head`.
    outputs: [f64; MAX_DELAY + 2],
    head: usize,
    delay: usize,
    /// Q's stage outputs \[N\]; the last of the first `order` is d̂.
    q: [f64; MAX_Q_ORDER],
    order: usize,
    proper: bool,
    /// Q's input \[N\]: the newest bracket formed.
    input: f64,
    /// The scaled integral gain `integral · kI T` \[N/m\].
    ki_t: f64,
    samples: usize,
}

impl DisturbanceObserverState {
    /// The output computed `back` samples before the newest one.
    #[inline(always)]
    fn output(&self, back: usize) -> f64 {
        let n = self.outputs.len();
        self.outputs[(self.head + n - back % n) % n]
    }

    /// Advances Q one sample on `input`. Proper stages feed each stage its predecessor's new
    /// output; strictly proper ones its previous output (so the last stage updates first).
    #[inline(always)]
    fn filter(&mut self) {
        let (a, b) = (self.a, 1.0 - self.a);
        if self.proper {
            let mut x = self.input;
            for y in &mut self.q[..self.order] {
                *y = a * *y + b * x;
                x = *y;
            }
        } else {
            for i in (0..self.order).rev() {
                let x = if i == 0 { self.input } else { self.q[i - 1] };
                self.q[i] = a * self.q[i] + b * x;
            }
        }
    }

    /// The disturbance estimate d̂ \[N\]: Q's last stage.
    #[inline(always)]
    fn estimate(&self) -> f64 {
        self.q[self.order - 1]
    }
}

impl ControlState for DisturbanceObserverState {
    #[inline(always)]
    fn core(&self) -> &PidCore {
        &self.core
    }

    #[inline(always)]
    fn step(&mut self, reference: f64, vff: f64, aff: f64, sff: f64, measured: f64) -> f64 {
        self.x = [measured, self.x[0], self.x[1]];
        // Strictly proper: this sample's filter states from last sample's input.
        if !self.proper {
            self.filter();
        }
        // The bracket: m·a over the last two intervals minus the commands that acted over them
        // (computed d and d+1 samples before the previous sample).
        if self.samples >= 2 {
            let accel_force = self.m_t2 * (self.x[0] - 2.0 * self.x[1] + self.x[2]);
            let applied = 0.5 * (self.output(self.delay) + self.output(self.delay + 1));
            self.input = accel_force - applied;
        }
        // Proper: this sample's bracket enters this sample's estimate.
        if self.proper {
            self.filter();
        }
        self.samples += 1;
        let u = self
            .core
            .step(reference - measured, self.ki_t, vff, aff, sff)
            - self.estimate();
        let n = self.outputs.len();
        self.head = (self.head + 1) % n;
        self.outputs[self.head] = u;
        u
    }

    /// The disturbance estimate d̂ \[N\] (recorded in the model-friction channel).
    #[inline(always)]
    fn model_force(&self) -> f64 {
        self.estimate()
    }
}
