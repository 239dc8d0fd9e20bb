//! Dither: `u[k] = PID[k] + A env[k] sin(2π f (k - k_on) T)` from the end of each move until
//! the error has stayed inside `±off_band` for `off_hold`, then a linear fade over `fade`
//! (niasa-core's `control/dither.rs`, operation for operation).

use crate::error::{finite, non_negative, positive, samples, InvalidParameter, Result};
use crate::input::{Measurement, Sensor};
use crate::move_end::MoveEnd;
use crate::pid::{Loop, PidCore, PidGains, PidParams};
use crate::{Law, Real, Start};

/// Dither coefficients.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
#[repr(C)]
pub struct DitherParams<T> {
    /// The base PID.
    pub pid: PidParams<T>,
    /// Amplitude A (N).
    pub amplitude: T,
    /// `2π f T` [rad/sample].
    pub omega_t: T,
    /// In-position band that switches the dither off (m).
    pub off_band: T,
    /// Samples the error must stay inside the band.
    pub hold: u32,
    /// Fade-out length (samples) (0: off at once).
    pub fade: u32,
}

/// Dither state.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
#[repr(C)]
pub struct DitherState<T> {
    /// The encoder's memory.
    pub sensor: Sensor<T>,
    /// The PID's state.
    pub pid: PidCore<T>,
    /// End-of-move detector.
    pub move_end: MoveEnd,
    /// Samples since the dither switched on.
    pub phase: u32,
    /// Consecutive samples inside the band.
    pub inside: u32,
    /// Samples into the fade-out (meaningful while `fading`).
    pub fade_step: u32,
    /// Whether the dither is on.
    pub on: bool,
    /// Whether the fade-out has begun.
    pub fading: bool,
}

impl<T: Real> DitherParams<T> {
    /// Amplitude `amplitude` (N) at `frequency_hz` (Hz) (below Nyquist), off after the error
    /// stays inside `off_band` (m) for `off_hold` (s), faded over `fade` (s).
    pub fn new(
        gains: &PidGains,
        lp: &Loop,
        amplitude: f64,
        frequency_hz: f64,
        off_band: f64,
        off_hold: f64,
        fade: f64,
    ) -> Result<Self> {
        let pid = PidParams::new(gains, lp)?;
        finite("amplitude", amplitude, "N")?;
        positive("frequency_hz", frequency_hz, "Hz")?;
        if frequency_hz >= 0.5 / lp.period {
            return Err(InvalidParameter {
                name: "frequency_hz",
                value: f64::NAN,
                unit: "Hz",
                reason: "must lie below the Nyquist frequency",
            });
        }
        non_negative("off_band", off_band, "m")?;
        non_negative("off_hold", off_hold, "s")?;
        non_negative("fade", fade, "s")?;
        let period = lp.period;
        Ok(Self {
            pid,
            amplitude: T::from_f64(amplitude),
            omega_t: T::from_f64(2.0 * core::f64::consts::PI * frequency_hz * period),
            off_band: T::from_f64(off_band),
            hold: samples("off_hold", off_hold, libm::ceil(off_hold / period))?,
            fade: samples("fade", fade, libm::round(fade / period))?,
        })
    }
}

impl<T: Real> Law<T> for DitherParams<T> {
    law_parts!(DitherState);

    fn start(&self, start: &Start<T>) -> Result<DitherState<T>> {
        start.validate()?;
        Ok(DitherState {
            sensor: start.sensor(self.pid.resolution),
            pid: self.pid.core(start),
            move_end: MoveEnd::default(),
            ..DitherState::default()
        })
    }

    #[inline(always)]
    fn step(&self, s: &mut DitherState<T>, m: &Measurement<T>, vff: T, aff: T, sff: T) -> T {
        let e = m.error;
        if s.move_end.update(m.reference_key) {
            s.on = true;
            s.phase = 0;
            s.inside = 0;
            s.fading = false;
        }
        if s.on && !s.fading {
            s.inside = if e.abs() < self.off_band {
                s.inside.saturating_add(1)
            } else {
                0
            };
            if s.inside >= self.hold.max(1) {
                s.fading = true;
                s.fade_step = 0;
            }
        }
        let envelope = if !s.fading {
            T::ONE
        } else if s.fade_step >= self.fade {
            s.on = false;
            s.fading = false;
            T::ZERO
        } else {
            let n = s.fade_step;
            s.fade_step += 1;
            T::ONE - T::from_u32(n) / T::from_u32(self.fade)
        };
        let u = self.pid.step(&mut s.pid, e, self.pid.ki_t, vff, aff, sff);
        if s.on {
            let d = envelope * self.amplitude * (self.omega_t * T::from_u32(s.phase)).sin();
            s.phase = s.phase.saturating_add(1);
            u + d
        } else {
            u
        }
    }
}
