//! The discrete PID of eq. 2 (the base of every law of the family).
//!
//! Discrete form, at sample k with period T, error `e[k] = r[k] - x_m[k]` on the *measured*
//! position (units: force, so the gains are those of eq. 2):
//!
//! * integral, backward rectangular rule on the current error:
//!   `I[k] = I[k-1] + T kI e[k]` (a law may add to the integral gain, see [`PidCore::step`]),
//!   clamped to the amplifier's force limit (anti-windup);
//! * derivative of the *error* (eq. 2 differentiates e), backward difference through a
//!   first-order low-pass of corner `derivative_cutoff`:
//!   `D[k] = a*D[k-1] + kD*(1-a)/T * (e[k] - e[k-1])`, `a = exp(-2π f_d T)` (`a = 0`: unfiltered);
//! * output `u[k] = kP e[k] + I[k] + D[k] + kvff v_ff[k] + kaff a_ff[k] + ksff s_ff[k]`, where
//!   the feedforward's velocity, acceleration and snap follow the [`FeedforwardTiming`] rule: by
//!   default the mean reference velocity, acceleration and snap over the hold interval in which
//!   the command will act (see [`crate::sim`] for the rule and its delay).

use super::{ControlLaw, ControlStart, ControlState};
use crate::error::{finite, non_negative, positive, NiasaError, Result};
use crate::exp::exp;

crate::choice::choice! {
    /// Which reference samples the velocity and acceleration feedforward use.
    ///
    /// With `d` samples of computational delay and period `T`, the command computed at sample
    /// `k` acts over the hold interval `[(k+d)T, (k+d+1)T)`.
    #[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
    pub enum FeedforwardTiming for "feedforward_timing" {
        /// The mean reference velocity, acceleration and snap over the interval in which the
        /// command acts: `kvff (r[k+d+1] - r[k+d])/T + kaff (v_ref[k+d+1] - v_ref[k+d])/T +
        /// ksff (j_ref[k+d+1] - j_ref[k+d])/T`. A zero-order hold of the first two moves a mass
        /// `kaff` along the reference's velocity samples exactly; its position then leads by
        /// `(T²/12)(a_ref - a_ref(0))` where the acceleration ramps, which the snap term at
        /// `ksff = -kaff T²/12` removes to O(T⁴). The default: a trajectory generator knows the
        /// reference ahead and a drive with a known delay applies its feedforward for the
        /// interval it acts in.
        #[default]
        Interval = "interval",
        /// The reference's own samples at `k`: `kvff v_ref[k] + kaff a_ref[k]`, delayed like
        /// the feedback (the form before niasa 0.2; it acts `d` samples late plus half an
        /// interval). It has no snap term: a non-zero `ksff` is refused.
        Sampled = "sampled",
    }
}

/// PID gains and feedforward (force units).
#[derive(Debug, Clone, Copy, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Deserialize))]
pub struct Pid {
    /// Proportional gain kP \[N/m\].
    pub kp: f64,
    /// Integral gain kI \[N/(m·s)\].
    pub ki: f64,
    /// Derivative gain kD \[N·s/m\].
    pub kd: f64,
    /// Corner of the derivative low-pass \[Hz\]; `None` is an unfiltered backward difference.
    pub derivative_cutoff: Option<f64>,
    /// Velocity feedforward \[N·s/m\].
    pub kvff: f64,
    /// Acceleration feedforward \[N·s²/m\] (the moving mass, when tuned).
    pub kaff: f64,
    /// Snap feedforward \[N·s⁴/m\] on the interval-mean reference snap
    /// `(j_ref[k+d+1] - j_ref[k+d])/T` (interval timing only; the reference must carry its
    /// jerk). `-kaff T²/12` cancels the interval acceleration feedforward's `(T²/12) a` lead on
    /// a rigid mass; 0 (the default) is no snap feedforward.
    #[cfg_attr(feature = "serde", serde(default))]
    pub ksff: f64,
    /// Which reference samples the feedforward uses.
    pub feedforward_timing: FeedforwardTiming,
}

impl Pid {
    /// Whether the feedforward is on (a non-zero `kvff`, `kaff` or `ksff`) with interval
    /// timing: the loop then reads the reference `delay_samples + 1` samples ahead.
    pub fn interval_feedforward(&self) -> bool {
        self.feedforward_timing == FeedforwardTiming::Interval
            && (self.kvff != 0.0 || self.kaff != 0.0 || self.ksff != 0.0)
    }

    /// Validates the gains.
    pub fn validate(&self) -> Result<()> {
        non_negative("kp", self.kp, "N/m")?;
        non_negative("ki", self.ki, "N/(m*s)")?;
        non_negative("kd", self.kd, "N*s/m")?;
        if let Some(f) = self.derivative_cutoff {
            positive("derivative_cutoff", f, "Hz")?;
        }
        finite("kvff", self.kvff, "N*s/m")?;
        finite("kaff", self.kaff, "N*s^2/m")?;
        finite("ksff", self.ksff, "N*s^4/m")?;
        if self.ksff != 0.0 && self.feedforward_timing == FeedforwardTiming::Sampled {
            return Err(NiasaError::InvalidParameter {
                name: "ksff",
                value: self.ksff,
                unit: "N*s^4/m",
                reason: "snap feedforward needs feedforward_timing = \"interval\" (the sampled \
                         rule has no snap term)",
            });
        }
        Ok(())
    }
}

/// The PID arithmetic every law shares, with its per-period constants.
#[derive(Debug, Clone, Copy)]
pub struct PidCore {
    kp: f64,
    kd_gain: f64,
    alpha: f64,
    /// `kI T` \[N/m\].
    pub ki_t: f64,
    kvff: f64,
    kaff: f64,
    ksff: f64,
    limit: f64,
    /// Integral term \[N\].
    pub integral: f64,
    /// Filtered derivative term \[N\].
    pub derivative: f64,
    /// Previous error \[m\].
    pub prev_error: f64,
}

impl PidCore {
    /// Fresh arithmetic for `pid` at period `period` \[s\], integral clamped to ±`force_limit`
    /// \[N\].
    pub fn new(pid: &Pid, period: f64, force_limit: f64, start: &ControlStart) -> Result<Self> {
        pid.validate()?;
        finite("start.integrator", start.integral, "N")?;
        let alpha = match pid.derivative_cutoff {
            Some(f) => exp(-2.0 * std::f64::consts::PI * f * period),
            None => 0.0,
        };
        Ok(Self {
            kp: pid.kp,
            kd_gain: pid.kd * (1.0 - alpha) / period,
            alpha,
            ki_t: pid.ki * period,
            kvff: pid.kvff,
            kaff: pid.kaff,
            ksff: pid.ksff,
            limit: force_limit,
            integral: start.integral.clamp(-force_limit, force_limit),
            derivative: 0.0,
            prev_error: start.error,
        })
    }

    /// One sample with integral gain `gain_t` (`kI T` plus whatever the law adds) \[N/m\]:
    /// returns the force command \[N\] for error `e` \[m\] and feedforward inputs `vff`
    /// \[m/s\], `aff` \[m/s²\], `sff` \[m/s⁴\].
    #[inline(always)]
    pub fn step(&mut self, e: f64, gain_t: f64, vff: f64, aff: f64, sff: f64) -> f64 {
        self.integral = (self.integral + gain_t * e).clamp(-self.limit, self.limit);
        self.derivative = self.alpha * self.derivative + self.kd_gain * (e - self.prev_error);
        self.prev_error = e;
        let u = self.kp * e + self.integral + self.derivative + self.kvff * vff + self.kaff * aff;
        self.with_snap(u, sff)
    }

    /// The feedforward force \[N\].
    #[inline(always)]
    pub fn feedforward(&self, vff: f64, aff: f64, sff: f64) -> f64 {
        self.with_snap(self.kvff * vff + self.kaff * aff, sff)
    }

    /// `u` plus the snap feedforward `ksff sff` \[N\]; `u` itself (same bits) when `ksff = 0`.
    #[inline(always)]
    fn with_snap(&self, u: f64, sff: f64) -> f64 {
        if self.ksff != 0.0 {
            u + self.ksff * sff
        } else {
            u
        }
    }
}

/// Running state of a plain PID.
#[derive(Debug, Clone, Copy)]
pub struct PidState(PidCore);

impl ControlLaw for Pid {
    type State = PidState;

    fn validate(&self) -> Result<()> {
        Pid::validate(self)
    }

    fn pid(&self) -> &Pid {
        self
    }

    fn start(&self, period: f64, force_limit: f64, start: &ControlStart) -> Result<PidState> {
        Ok(PidState(PidCore::new(self, period, force_limit, start)?))
    }
}

impl ControlState for PidState {
    #[inline(always)]
    fn core(&self) -> &PidCore {
        &self.0
    }

    #[inline(always)]
    fn step(&mut self, reference: f64, vff: f64, aff: f64, sff: f64, measured: f64) -> f64 {
        let gain_t = self.0.ki_t;
        self.0.step(reference - measured, gain_t, vff, aff, sff)
    }
}
