//! A disturbance observer (DOB): `u[k] = PID[k] - d̂[k]`, `d̂ = Q(z) (m a_meas - u_applied)`
//! (niasa-core's `control/disturbance_observer.rs`, operation for operation).
//!
//! `a_meas[k] = (x_m[k] - 2 x_m[k-1] + x_m[k-2]) / T²` (in integer counts with a count
//! reference), `u_applied` the mean of the outputs `d` and `d+1` samples before the previous
//! one, Q `q_order` cascaded first-order low-passes `y = a y + (1-a) x`, proper (`x[k]`) or
//! strictly proper (`x[k-1]`); the base PID's integral gain scaled by `integral`.

use crate::error::{non_negative, positive, InvalidParameter, Result};
use crate::input::{Measurement, Sensor};
use crate::pid::{Loop, PidCore, PidGains, PidParams};
use crate::real::exp64;
use crate::{Law, Real, Start};

/// Longest computational delay the observer's history holds (samples).
pub const MAX_DELAY: usize = 16;

/// Most first-order stages Q may have.
pub const MAX_Q_ORDER: usize = 4;

/// Outputs the observer remembers (`MAX_DELAY + 2`).
const HISTORY: usize = MAX_DELAY + 2;

// The state's arrays are written with literal lengths so that the C header has them.
const _: () = assert!(HISTORY == 18 && MAX_Q_ORDER == 4);

/// Disturbance observer coefficients.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
#[repr(C)]
pub struct DisturbanceObserverParams<T> {
    /// The base PID.
    pub pid: PidParams<T>,
    /// Q's pole `exp(-2π f T)` [-].
    pub a: T,
    /// Nominal mass over T² [kg/s²].
    pub m_t2: T,
    /// `integral · kI T` [N/m].
    pub ki_t: T,
    /// The loop's computational delay (samples), at most [`MAX_DELAY`].
    pub delay: u32,
    /// Q's stages, 1 to [`MAX_Q_ORDER`].
    pub order: u32,
    /// Whether each stage is proper.
    pub proper: bool,
}

/// Disturbance observer state.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
#[repr(C)]
pub struct DisturbanceObserverState<T> {
    /// The encoder's memory.
    pub sensor: Sensor<T>,
    /// The PID's state.
    pub pid: PidCore<T>,
    /// Measured positions at k, k-1, k-2 (m).
    pub x: [T; 3],
    /// The same (counts).
    pub c: [i64; 3],
    /// Ring buffer of past outputs (N), newest at `head`.
    pub outputs: [T; 18],
    /// Q's stage outputs (N).
    pub q: [T; 4],
    /// Q's input (N).
    pub input: T,
    /// Index of the newest output.
    pub head: u32,
    /// Samples run (saturating).
    pub samples: u32,
}

impl<T: Real> DisturbanceObserverParams<T> {
    /// Nominal `mass` (kg), Q's corner `bandwidth_hz` (Hz) (below Nyquist), factor
    /// `integral` [-] on kI, `q_order` stages, `proper` or strictly proper, for a loop of
    /// `delay` samples.
    #[allow(clippy::too_many_arguments)]
    pub fn new(
        gains: &PidGains,
        lp: &Loop,
        mass: f64,
        bandwidth_hz: f64,
        integral: f64,
        q_order: u32,
        proper: bool,
        delay: u32,
    ) -> Result<Self> {
        let pid = PidParams::<f64>::new(gains, lp)?;
        positive("mass", mass, "kg")?;
        positive("bandwidth_hz", bandwidth_hz, "Hz")?;
        if bandwidth_hz >= 0.5 / lp.period {
            return Err(InvalidParameter {
                name: "bandwidth_hz",
                value: f64::NAN,
                unit: "Hz",
                reason: "must lie below the Nyquist frequency",
            });
        }
        non_negative("integral", integral, "")?;
        if !(1..=MAX_Q_ORDER as u32).contains(&q_order) {
            return Err(InvalidParameter {
                name: "q_order",
                value: f64::NAN,
                unit: "",
                reason: "Q has 1 to 4 stages",
            });
        }
        if delay as usize > MAX_DELAY {
            return Err(InvalidParameter {
                name: "delay_samples",
                value: f64::NAN,
                unit: "samples",
                reason: "the disturbance observer holds at most 16 samples of delay",
            });
        }
        let period = lp.period;
        Ok(Self {
            pid: PidParams::new(gains, lp)?,
            a: T::from_f64(exp64(-2.0 * core::f64::consts::PI * bandwidth_hz * period)),
            m_t2: T::from_f64(mass / (period * period)),
            ki_t: T::from_f64(pid.ki_t * integral),
            delay,
            order: q_order,
            proper,
        })
    }

    /// The output computed `back` samples before the newest one.
    #[inline(always)]
    fn output(s: &DisturbanceObserverState<T>, back: usize) -> T {
        s.outputs[(s.head as usize + HISTORY - back % HISTORY) % HISTORY]
    }

    /// Advances Q one sample on its input.
    #[inline(always)]
    fn filter(&self, s: &mut DisturbanceObserverState<T>) {
        let (a, b) = (self.a, T::ONE - self.a);
        let order = (self.order as usize).clamp(1, MAX_Q_ORDER);
        if self.proper {
            let mut x = s.input;
            for y in &mut s.q[..order] {
                *y = a * *y + b * x;
                x = *y;
            }
        } else {
            for i in (0..order).rev() {
                let x = if i == 0 { s.input } else { s.q[i - 1] };
                s.q[i] = a * s.q[i] + b * x;
            }
        }
    }

    /// The disturbance estimate d̂ (N) of `state`.
    #[inline(always)]
    pub fn estimate(&self, s: &DisturbanceObserverState<T>) -> T {
        s.q[(self.order as usize).clamp(1, MAX_Q_ORDER) - 1]
    }
}

impl<T: Real> Law<T> for DisturbanceObserverParams<T> {
    law_parts!(DisturbanceObserverState);

    fn start(&self, start: &Start<T>) -> Result<DisturbanceObserverState<T>> {
        start.validate()?;
        let sensor = start.sensor(self.pid.resolution);
        let pid = self.pid.core(start);
        Ok(DisturbanceObserverState {
            sensor,
            x: [sensor.prev_measured; 3],
            c: [start.counts; 3],
            outputs: [pid.integral; HISTORY],
            pid,
            q: [T::ZERO; MAX_Q_ORDER],
            input: T::ZERO,
            head: 0,
            samples: 0,
        })
    }

    #[inline(always)]
    fn model_force(&self, state: &DisturbanceObserverState<T>) -> T {
        self.estimate(state)
    }

    #[inline(always)]
    fn step(
        &self,
        s: &mut DisturbanceObserverState<T>,
        m: &Measurement<T>,
        vff: T,
        aff: T,
        sff: T,
    ) -> T {
        s.x = [m.measured, s.x[0], s.x[1]];
        s.c = [m.counts, s.c[0], s.c[1]];
        if !self.proper {
            self.filter(s);
        }
        if s.samples >= 2 {
            let accel_force = if m.in_counts {
                let d2 = s.c[0]
                    .wrapping_sub(s.c[1].wrapping_mul(2))
                    .wrapping_add(s.c[2]);
                self.m_t2 * (T::from_i64(d2) * self.pid.resolution)
            } else {
                self.m_t2 * (s.x[0] - T::TWO * s.x[1] + s.x[2])
            };
            let d = self.delay as usize;
            let applied = T::from_f64(0.5) * (Self::output(s, d) + Self::output(s, d + 1));
            s.input = accel_force - applied;
        }
        if self.proper {
            self.filter(s);
        }
        s.samples = s.samples.saturating_add(1);
        let u = self.pid.step(&mut s.pid, m.error, self.ki_t, vff, aff, sff) - self.estimate(s);
        s.head = ((s.head as usize + 1) % HISTORY) as u32;
        s.outputs[s.head as usize] = u;
        u
    }
}
