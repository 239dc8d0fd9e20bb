//! The discrete PID of eq. 2 (the base of every law of the family): its SI parameters; the
//! per-sample arithmetic is niasa-control's (`niasa_control::pid`).
//!
//! Discrete form, at sample k with period T, error `e[k] = r[k] - x_m[k]` on the *measured*
//! position (units: force, so the gains are those of eq. 2):
//!
//! * integral, backward rectangular rule on the current error:
//!   `I[k] = I[k-1] + T kI e[k]` (a law may add to the integral gain),
//!   clamped to the amplifier's force limit (anti-windup);
//! * derivative of the *error* (eq. 2 differentiates e), backward difference through a
//!   first-order low-pass of corner `derivative_cutoff`:
//!   `D[k] = a*D[k-1] + kD*(1-a)/T * (e[k] - e[k-1])`, `a = exp(-2π f_d T)` (`a = 0`: unfiltered);
//! * output `u[k] = kP e[k] + I[k] + D[k] + kvff v_ff[k] + kaff a_ff[k] + ksff s_ff[k]`, where
//!   the feedforward's velocity, acceleration and snap follow the [`FeedforwardTiming`] rule: by
//!   default the mean reference velocity, acceleration and snap over the hold interval in which
//!   the command will act (see [`crate::sim`] for the rule and its delay).

use niasa_control::{Loop, PidGains, PidParams, PidState, Real};

use super::law_state::refused;
use super::{Compensator, ControlStart, VectorLaw};
use crate::error::{finite, non_negative, positive, NiasaError, Result};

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

impl Pid {
    /// The SI gains in niasa-control's form (`derivative_cutoff` 0 for an unfiltered
    /// difference); the snap feedforward goes on the coefficients (`PidParams::snap`).
    pub fn gains(&self) -> PidGains {
        PidGains {
            kp: self.kp,
            ki: self.ki,
            kd: self.kd,
            derivative_cutoff: self.derivative_cutoff.unwrap_or(0.0),
            kvff: self.kvff,
            kaff: self.kaff,
        }
    }
}

impl Compensator for Pid {
    type Law<T: Real> = PidParams<T>;

    fn base(&self) -> &Pid {
        self
    }

    fn check(&self) -> Result<()> {
        Ok(())
    }

    fn law<T: Real>(
        &self,
        gains: &PidGains,
        lp: &Loop,
        _start: &ControlStart,
    ) -> Result<PidParams<T>> {
        PidParams::new(gains, lp).map_err(refused)
    }

    #[inline(always)]
    fn vector_law<'a>(
        law: &'a PidParams<f64>,
        state: &'a mut PidState<f64>,
    ) -> Option<VectorLaw<'a>> {
        Some(VectorLaw::Pid(law, state))
    }
}
