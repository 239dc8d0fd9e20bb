//! The discrete PID of the paper's eq. 2 with velocity and acceleration feedforward (PID+AFF),
//! the base of every law: niasa-core's `control/pid.rs`, operation for operation.
//!
//! At sample k with error `e[k]` (m):
//!
//! * `I[k] = clamp(I[k-1] + g e[k], ±limit)`, `g = kI T` (a law may add to it);
//! * `D[k] = a D[k-1] + kD (1-a)/T (e[k] - e[k-1])`, `a = exp(-2π f_d T)` (0: unfiltered);
//! * `u[k] = kP e[k] + I[k] + D[k] + kvff v_ff[k] + kaff a_ff[k]` (N), plus `ksff s_ff[k]`
//!   when the snap feedforward `ksff` is not 0 (`u[k]` itself, same bits, when it is).

use crate::error::{finite, non_negative, positive, Result};
use crate::input::{Measurement, Sensor};
use crate::real::exp64;
use crate::{Law, Real, Start};

/// PID gains in SI units (force command).
#[derive(Debug, Clone, Copy, PartialEq)]
#[repr(C)]
pub struct PidGains {
    /// Proportional gain kP [N/m].
    pub kp: f64,
    /// Integral gain kI [N/(m·s)].
    pub ki: f64,
    /// Derivative gain kD [N·s/m].
    pub kd: f64,
    /// Corner of the derivative's first-order low-pass (Hz); 0 is an unfiltered difference.
    pub derivative_cutoff: f64,
    /// Velocity feedforward [N·s/m].
    pub kvff: f64,
    /// Acceleration feedforward [N·s²/m].
    pub kaff: f64,
}

/// The loop a law runs in.
#[derive(Debug, Clone, Copy, PartialEq)]
#[repr(C)]
pub struct Loop {
    /// Sample period T (s).
    pub period: f64,
    /// Amplifier force limit (N) (the integral's anti-windup clamp).
    pub force_limit: f64,
    /// Encoder resolution [m/count].
    pub resolution: f64,
}

impl Loop {
    /// Checks the loop's constants.
    pub fn validate(&self) -> Result<()> {
        positive("period", self.period, "s")?;
        non_negative("force_limit", self.force_limit, "N")?;
        positive("encoder_resolution", self.resolution, "m")?;
        Ok(())
    }
}

/// The PID's per-sample coefficients (immutable while running).
#[derive(Debug, Clone, Copy, PartialEq, Default)]
#[repr(C)]
pub struct PidParams<T> {
    /// kP [N/m].
    pub kp: T,
    /// kI T [N/m].
    pub ki_t: T,
    /// kD (1-a)/T [N/m].
    pub kd_gain: T,
    /// Derivative filter pole a [-].
    pub alpha: T,
    /// Velocity feedforward [N·s/m].
    pub kvff: T,
    /// Acceleration feedforward [N·s²/m].
    pub kaff: T,
    /// Integral clamp (N).
    pub limit: T,
    /// Encoder resolution [m/count].
    pub resolution: T,
    /// Snap feedforward [N·s⁴/m] (0: none; [`PidParams::snap`]).
    pub ksff: T,
}

/// The PID's running state.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
#[repr(C)]
pub struct PidCore<T> {
    /// Integral term (N).
    pub integral: T,
    /// Filtered derivative term (N).
    pub derivative: T,
    /// Previous error (m).
    pub prev_error: T,
}

impl<T: Real> PidParams<T> {
    /// Coefficients of `gains` in loop `lp`, computed in f64 and rounded to `T`.
    pub fn new(gains: &PidGains, lp: &Loop) -> Result<Self> {
        non_negative("kp", gains.kp, "N/m")?;
        non_negative("ki", gains.ki, "N/(m*s)")?;
        non_negative("kd", gains.kd, "N*s/m")?;
        non_negative("derivative_cutoff", gains.derivative_cutoff, "Hz")?;
        finite("kvff", gains.kvff, "N*s/m")?;
        finite("kaff", gains.kaff, "N*s^2/m")?;
        lp.validate()?;
        let period = lp.period;
        let alpha = if gains.derivative_cutoff > 0.0 {
            exp64(-2.0 * core::f64::consts::PI * gains.derivative_cutoff * period)
        } else {
            0.0
        };
        Ok(Self {
            kp: T::from_f64(gains.kp),
            ki_t: T::from_f64(gains.ki * period),
            kd_gain: T::from_f64(gains.kd * (1.0 - alpha) / period),
            alpha: T::from_f64(alpha),
            kvff: T::from_f64(gains.kvff),
            kaff: T::from_f64(gains.kaff),
            limit: T::from_f64(lp.force_limit),
            resolution: T::from_f64(lp.resolution),
            ksff: T::ZERO,
        })
    }

    /// The same coefficients with snap feedforward `ksff` [N·s⁴/m] on the snap input `sff` of
    /// [`Law::step`] (niasa-core's interval-mean reference snap).
    pub fn snap(self, ksff: f64) -> Result<Self> {
        finite("ksff", ksff, "N*s^4/m")?;
        Ok(Self {
            ksff: T::from_f64(ksff),
            ..self
        })
    }

    /// The feedforward force (N) for `vff` [m/s], `aff` [m/s²] and `sff` [m/s⁴].
    #[inline(always)]
    pub fn feedforward(&self, vff: T, aff: T, sff: T) -> T {
        self.with_snap(self.kvff * vff + self.kaff * aff, sff)
    }

    /// `u` plus the snap feedforward `ksff sff` (N); `u` itself (same bits) when `ksff = 0`.
    #[inline(always)]
    fn with_snap(&self, u: T, sff: T) -> T {
        if self.ksff != T::ZERO {
            u + self.ksff * sff
        } else {
            u
        }
    }

    /// A fresh state at `start`.
    pub fn core(&self, start: &Start<T>) -> PidCore<T> {
        PidCore {
            integral: start.integral.clamp(-self.limit, self.limit),
            derivative: T::ZERO,
            prev_error: start.error(self.resolution),
        }
    }

    /// One sample with integral gain `gain_t` [N/m]: the command (N) for error `e` (m) and
    /// feedforward inputs `vff` [m/s], `aff` [m/s²], `sff` [m/s⁴].
    #[inline(always)]
    pub fn step(&self, s: &mut PidCore<T>, e: T, gain_t: T, vff: T, aff: T, sff: T) -> T {
        s.integral = (s.integral + gain_t * e).clamp(-self.limit, self.limit);
        s.derivative = self.alpha * s.derivative + self.kd_gain * (e - s.prev_error);
        s.prev_error = e;
        let u = self.kp * e + s.integral + s.derivative + self.kvff * vff + self.kaff * aff;
        self.with_snap(u, sff)
    }
}

/// Running state of a plain PID.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
#[repr(C)]
pub struct PidState<T> {
    /// The encoder's memory.
    pub sensor: Sensor<T>,
    /// The PID's state.
    pub pid: PidCore<T>,
}

impl<T: Real> Law<T> for PidParams<T> {
    law_parts!(@state PidState);

    fn base(&self) -> &PidParams<T> {
        self
    }

    fn base_mut(&mut self) -> &mut PidParams<T> {
        self
    }

    fn start(&self, start: &Start<T>) -> Result<PidState<T>> {
        start.validate()?;
        Ok(PidState {
            sensor: start.sensor(self.resolution),
            pid: self.core(start),
        })
    }

    #[inline(always)]
    fn step(&self, s: &mut PidState<T>, m: &Measurement<T>, vff: T, aff: T, sff: T) -> T {
        self.step(&mut s.pid, m.error, self.ki_t, vff, aff, sff)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::Reference;

    fn params() -> PidParams<f64> {
        let gains = PidGains {
            kp: 3.2e5,
            ki: 1.1e7,
            kd: 540.0,
            derivative_cutoff: 2100.0,
            kvff: 12.5,
            kaff: 2.35,
        };
        let lp = Loop {
            period: 1.0 / 8000.0,
            force_limit: 12.0,
            resolution: 4e-6 / 65536.0,
        };
        PidParams::new(&gains, &lp).unwrap()
    }

    /// Fails if `ksff = 0` changes a bit of the command whatever the snap input (the golden
    /// digests of every law rest on it), or if a non-zero `ksff` does not add `ksff · sff`
    /// after the rest of the sum, to the command and to the feedforward alone.
    #[test]
    fn snap_feedforward_adds_only_when_on() {
        let plain = params();
        let snap = plain.snap(-2.35 / (12.0 * 8000.0 * 8000.0)).unwrap();
        let start = Start::at_rest(Reference::Meters(0.0), 0);
        let (mut a, mut b, mut c) = (plain.core(&start), plain.core(&start), snap.core(&start));
        for k in 0..200 {
            let e = 1e-7 * libm::sin(k as f64 * 0.3);
            let (v, acc, s) = (0.01, 2.0 * libm::cos(k as f64), 1e9 * (k as f64 - 99.5));
            let u0 = plain.step(&mut a, e, plain.ki_t, v, acc, 0.0);
            let u1 = plain.step(&mut b, e, plain.ki_t, v, acc, s);
            assert_eq!(u0.to_bits(), u1.to_bits());
            let u2 = snap.step(&mut c, e, snap.ki_t, v, acc, s);
            assert_eq!(u2.to_bits(), (u0 + snap.ksff * s).to_bits());
            let f = snap.feedforward(v, acc, s);
            assert_eq!(
                f.to_bits(),
                (plain.feedforward(v, acc, s) + snap.ksff * s).to_bits()
            );
        }
        assert!(plain.snap(f64::NAN).is_err());
    }
}
