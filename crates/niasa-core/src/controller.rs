//! The discrete PID of eq. 2 and its NIASA extension, eq. 4.
//!
//! Discrete form, at sample k with period T, error `e[k] = r[k] - x_m[k]` on the *measured*
//! position (units: force, so the gains are those of eq. 2):
//!
//! * integral, backward rectangular rule on the current error:
//!   `I[k] = I[k-1] + T * (kI + slope[k]/tau_d) * e[k]`, clamped to the amplifier's force
//!   limit (anti-windup); `slope = 0` for a plain PID;
//! * derivative of the *error* (eq. 2 differentiates e), backward difference through a
//!   first-order low-pass of corner `derivative_cutoff`:
//!   `D[k] = a*D[k-1] + kD*(1-a)/T * (e[k] - e[k-1])`, `a = exp(-2π f_d T)` (`a = 0`: unfiltered);
//! * output `u[k] = kP e[k] + I[k] + D[k] + kvff v_ff[k] + kaff a_ff[k]`, where the
//!   feedforward's velocity and acceleration follow the [`FeedforwardTiming`] rule: by default
//!   the mean reference velocity and acceleration over the hold interval in which the command
//!   will act (see [`crate::sim`] for the rule and its delay).
//!
//! NIASA's model is a Dahl state driven by the measured position increments
//! `x_m[k] - x_m[k-1]`, updated exactly (see [`crate::friction`]). When the measured position
//! does not change, the model keeps its remembered direction. The slope in the integral gain is
//! taken *after* this sample's update, i.e. from the newest measured motion; it is the slope for
//! continued motion in the remembered direction: `dF̂/dx = sigma_hat * (1 - s F̂/fc_hat)^i`.
//!
//! A PID is a NIASA controller without a model: both run the same arithmetic, so NIASA with
//! `sigma_hat = 0` reproduces the base PID bit for bit.

use crate::error::{non_negative, positive, NiasaError, Result};
use crate::friction::{Dahl, DahlState, FrictionModel};

/// Which reference samples the velocity and acceleration feedforward use.
///
/// With `d` samples of computational delay and period `T`, the command computed at sample `k`
/// acts over the hold interval `[(k+d)T, (k+d+1)T)`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum FeedforwardTiming {
    /// The mean reference velocity and acceleration over the interval in which the command
    /// acts: `kvff (r[k+d+1] - r[k+d])/T + kaff (v_ref[k+d+1] - v_ref[k+d])/T`. A zero-order
    /// hold of this force moves a mass `kaff` along the reference's velocity samples exactly.
    /// The default: a trajectory generator knows the reference ahead and a drive with a known
    /// delay applies its feedforward for the interval it acts in.
    #[default]
    Interval,
    /// The reference's own samples at `k`: `kvff v_ref[k] + kaff a_ref[k]`, delayed like the
    /// feedback (the form before niasa 0.2; it acts `d` samples late plus half an interval).
    Sampled,
}

impl FeedforwardTiming {
    /// The rule named `name`: `"interval"` or `"sampled"`.
    pub fn parse(name: &str) -> Result<Self> {
        match name {
            "interval" => Ok(Self::Interval),
            "sampled" => Ok(Self::Sampled),
            other => Err(NiasaError::Inconsistent {
                name: "feedforward_timing",
                reason: format!("{other:?} is not one of \"interval\", \"sampled\""),
            }),
        }
    }
}

/// PID gains and feedforward (force units).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Pid {
    /// Proportional gain kP [N/m].
    pub kp: f64,
    /// Integral gain kI [N/(m·s)].
    pub ki: f64,
    /// Derivative gain kD [N·s/m].
    pub kd: f64,
    /// Corner of the derivative low-pass [Hz]; `None` is an unfiltered backward difference.
    pub derivative_cutoff: Option<f64>,
    /// Velocity feedforward [N·s/m].
    pub kvff: f64,
    /// Acceleration feedforward [N·s²/m] (the moving mass, when tuned).
    pub kaff: f64,
    /// Which reference samples the feedforward uses.
    pub feedforward_timing: FeedforwardTiming,
}

impl Pid {
    /// Whether the feedforward is on (a non-zero `kvff` or `kaff`) with interval timing: the
    /// loop then reads the reference `delay_samples + 1` samples ahead.
    pub fn interval_feedforward(&self) -> bool {
        self.feedforward_timing == FeedforwardTiming::Interval
            && (self.kvff != 0.0 || self.kaff != 0.0)
    }

    /// Validates the gains.
    pub fn validate(&self) -> Result<()> {
        non_negative("kp", self.kp, "N/m")?;
        non_negative("ki", self.ki, "N/(m*s)")?;
        non_negative("kd", self.kd, "N*s/m")?;
        if let Some(f) = self.derivative_cutoff {
            positive("derivative_cutoff", f, "Hz")?;
        }
        crate::error::finite("kvff", self.kvff, "N*s/m")?;
        crate::error::finite("kaff", self.kaff, "N*s^2/m")?;
        Ok(())
    }
}

/// NIASA friction model (eq. 4).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct NiasaModel {
    /// Design time constant tau_d [s].
    pub tau_d: f64,
    /// Model friction (`sigma_hat` [N/m], `fc_hat` [N], `shape`).
    pub model: Dahl,
}

/// A controller: base PID plus an optional NIASA model.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Controller {
    /// Base PID.
    pub pid: Pid,
    /// NIASA extension; `None` is the base PID.
    pub niasa: Option<NiasaModel>,
}

impl Controller {
    /// A plain PID.
    pub fn pid(pid: Pid) -> Self {
        Self { pid, niasa: None }
    }

    /// PID + NIASA with design time constant `tau_d` [s] and model `sigma_hat` [N/m],
    /// `fc_hat` [N], `shape` [-].
    pub fn niasa(pid: Pid, tau_d: f64, sigma_hat: f64, fc_hat: f64, shape: f64) -> Result<Self> {
        let c = Self {
            pid,
            niasa: Some(NiasaModel {
                tau_d,
                model: Dahl::new(sigma_hat, fc_hat, shape)?,
            }),
        };
        c.validate()?;
        Ok(c)
    }

    /// Validates gains and model.
    pub fn validate(&self) -> Result<()> {
        self.pid.validate()?;
        if let Some(n) = &self.niasa {
            positive("tau_d", n.tau_d, "s")?;
            Dahl::new(n.model.sigma, n.model.fc, n.model.shape).map_err(|e| match e {
                NiasaError::InvalidParameter {
                    name,
                    value,
                    unit,
                    reason,
                } => NiasaError::InvalidParameter {
                    name: match name {
                        "sigma" => "sigma_hat",
                        "fc" => "fc_hat",
                        other => other,
                    },
                    value,
                    unit,
                    reason,
                },
                other => other,
            })?;
        }
        Ok(())
    }
}

/// Running state of a controller, with its per-period constants.
#[derive(Debug, Clone, Copy)]
pub struct ControllerState {
    kp: f64,
    kd_gain: f64,
    alpha: f64,
    ki_t: f64,
    slope_t: f64,
    kvff: f64,
    kaff: f64,
    limit: f64,
    /// Integral term [N].
    pub integral: f64,
    /// Filtered derivative term [N].
    pub derivative: f64,
    /// Previous error [m].
    pub prev_error: f64,
    /// Previous measured position [m].
    pub prev_measured: f64,
    /// NIASA model state (a zero-stiffness model for a plain PID).
    pub model: DahlState,
}

/// A zero-stiffness model: slope 0, force 0; the state a plain PID carries.
const NO_MODEL: Dahl = Dahl {
    sigma: 0.0,
    fc: 1.0,
    shape: 1.0,
};

impl ControllerState {
    /// Fresh state for `controller` at period `period` [s], starting at measured position
    /// `measured` [m] with error `error` [m], model force `f_hat0` [N] and integral
    /// `integral0` [N]; the integral is clamped to ±`force_limit` [N].
    pub fn new(
        controller: &Controller,
        period: f64,
        force_limit: f64,
        measured: f64,
        error: f64,
        f_hat0: f64,
        integral0: f64,
    ) -> Result<Self> {
        controller.validate()?;
        let p = controller.pid;
        let alpha = match p.derivative_cutoff {
            Some(f) => (-2.0 * std::f64::consts::PI * f * period).exp(),
            None => 0.0,
        };
        let (model, slope_t) = match &controller.niasa {
            Some(n) => (n.model.state(f_hat0)?, period / n.tau_d),
            None => (NO_MODEL.state(0.0)?, 0.0),
        };
        Ok(Self {
            kp: p.kp,
            kd_gain: p.kd * (1.0 - alpha) / period,
            alpha,
            ki_t: p.ki * period,
            slope_t,
            kvff: p.kvff,
            kaff: p.kaff,
            limit: force_limit,
            integral: integral0.clamp(-force_limit, force_limit),
            derivative: 0.0,
            prev_error: error,
            prev_measured: measured,
            model,
        })
    }

    /// One control sample: returns the force command [N]. `vff` [m/s] and `aff` [m/s²] are the
    /// velocity and acceleration the feedforward multiplies (chosen by the loop's
    /// [`FeedforwardTiming`] rule).
    #[inline(always)]
    pub fn step(&mut self, reference: f64, vff: f64, aff: f64, measured: f64) -> f64 {
        let e = reference - measured;
        self.model.move_by(measured - self.prev_measured);
        self.prev_measured = measured;
        let gain_t = self.ki_t + self.slope_t * self.model.slope();
        self.integral = (self.integral + gain_t * e).clamp(-self.limit, self.limit);
        self.derivative = self.alpha * self.derivative + self.kd_gain * (e - self.prev_error);
        self.prev_error = e;
        self.kp * e + self.integral + self.derivative + self.kvff * vff + self.kaff * aff
    }

    /// The feedforward force [N] for velocity `vff` [m/s] and acceleration `aff` [m/s²].
    #[inline(always)]
    pub fn feedforward(&self, vff: f64, aff: f64) -> f64 {
        self.kvff * vff + self.kaff * aff
    }

    /// Model friction force F̂ [N].
    #[inline(always)]
    pub fn model_force(&self) -> f64 {
        self.model.force()
    }
}
