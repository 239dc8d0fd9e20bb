//! Model-based friction feedforward: the PID's output plus an online copy of a friction model.
//!
//! `u[k] = PID[k] + F̂[k]`, where F̂ is the force of a friction model of the family (any
//! member), advanced once per sample by the increment of its drive: the measured position
//! (`Drive::Measured`, `x_m[k] - x_m[k-1]`) or the reference (`Drive::Reference`,
//! `r[k] - r[k-1]`), with the sample period as the duration (for rate-dependent models). The
//! classic model-based compensation the paper argues "relies heavily on model accuracy"
//! (Armstrong-Hélouvry, Dupont, Canudas de Wit, Automatica 30, 1994, section 5.1).
//!
//! The one law of the family without a niasa-control port (it carries any of the five friction
//! models of [`crate::friction`]); its base PID is niasa-control's.

use niasa_control::{PidCore, PidParams};

use super::law_state::{control_loop, only_f64, pid_start, refused};
use super::{ControlLaw, ControlStart, ControlState, Pid};
use crate::error::Result;
use crate::friction::{AnyFrictionState, Friction};

crate::choice::choice! {
    /// What drives the online friction model.
    #[derive(Debug, Clone, Copy, PartialEq, Eq)]
    pub enum Drive for "drive" {
        /// The measured position increments.
        Measured = "measured",
        /// The reference increments.
        Reference = "reference",
    }
}

/// Friction feedforward parameters.
#[derive(Debug, Clone, Copy, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Deserialize))]
pub struct FrictionFeedforward {
    /// The base PID.
    pub pid: Pid,
    /// The friction model copied online.
    pub model: Friction,
    /// What drives it.
    pub drive: Drive,
}

impl ControlLaw for FrictionFeedforward {
    type State = FrictionFeedforwardState;

    fn validate(&self) -> Result<()> {
        self.pid.validate()?;
        self.model.validate()
    }

    fn pid(&self) -> &Pid {
        &self.pid
    }

    fn start(
        &self,
        period: f64,
        force_limit: f64,
        start: &ControlStart,
    ) -> Result<FrictionFeedforwardState> {
        self.validate()?;
        only_f64(
            start,
            "friction feedforward has no niasa-control port (it carries any friction model)",
        )?;
        let lp = control_loop(period, force_limit, start.resolution);
        let params = PidParams::new(&self.pid.gains(), &lp)
            .and_then(|p| p.snap(self.pid.ksff))
            .map_err(refused)?;
        Ok(FrictionFeedforwardState {
            core: pid_start(&params, start)?,
            params,
            model: self.model.state(start.friction_model)?,
            drive: self.drive,
            period,
            prev_measured: start.measured,
            prev_reference: f64::NAN,
        })
    }
}

/// Running state of friction feedforward.
#[derive(Debug, Clone, Copy)]
pub struct FrictionFeedforwardState {
    params: PidParams<f64>,
    core: PidCore<f64>,
    model: AnyFrictionState,
    drive: Drive,
    period: f64,
    prev_measured: f64,
    prev_reference: f64,
}

impl ControlState for FrictionFeedforwardState {
    #[inline(always)]
    fn step(&mut self, reference: f64, vff: f64, aff: f64, sff: f64, measured: f64) -> f64 {
        let dx = match self.drive {
            Drive::Measured => measured - self.prev_measured,
            Drive::Reference if self.prev_reference.is_nan() => 0.0,
            Drive::Reference => reference - self.prev_reference,
        };
        self.prev_measured = measured;
        self.prev_reference = reference;
        self.model.advance(dx, self.period);
        let (p, e) = (&self.params, reference - measured);
        p.step(&mut self.core, e, p.ki_t, vff, aff, sff) + self.model.force()
    }

    #[inline(always)]
    fn feedforward(&self, vff: f64, aff: f64, sff: f64) -> f64 {
        self.params.feedforward(vff, aff, sff)
    }

    #[inline(always)]
    fn model_force(&self) -> f64 {
        self.model.force()
    }

    #[inline(always)]
    fn integral(&self) -> f64 {
        self.core.integral
    }
}
