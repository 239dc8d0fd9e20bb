//! PID + NIASA (paper eq. 4): the integral gain follows a Dahl friction model.
//!
//! `I[k] = I[k-1] + T (kI + slope[k]/tau_d) e[k]` (otherwise the PID of [`super::pid`]).
//! The model is a Dahl state driven by the measured position increments `x_m[k] - x_m[k-1]`,
//! updated exactly (niasa-control's `dahl`, the arithmetic of [`crate::friction`]'s Dahl model). When the measured position does not change, the
//! model keeps its remembered direction. The slope in the integral gain is taken *after* this
//! sample's update, i.e. from the newest measured motion; it is the slope for continued motion
//! in the remembered direction: `dF̂/dx = sigma_hat * (1 - s F̂/fc_hat)^i`. With
//! `sigma_hat = 0` the law runs the base PID's arithmetic and reproduces it bit for bit. The
//! per-sample arithmetic is niasa-control's (`niasa_control::niasa`).

use niasa_control::{Loop, NiasaParams, NiasaState, PidGains, Real};

use super::law_state::refused;
use super::{Compensator, ControlLaw, ControlStart, Pid, VectorLaw};
use crate::error::{positive, Result};
use crate::friction::Dahl;

/// PID + NIASA parameters: the base PID, the design time constant and the model friction, a
/// Dahl model (`sigma_hat`, `fc_hat`, `shape`), named as the public API names them.
#[derive(Debug, Clone, Copy, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Deserialize))]
pub struct Niasa {
    /// The base PID.
    pub pid: Pid,
    /// Design time constant tau_d (s).
    pub tau_d: f64,
    /// Model pre-rolling stiffness `sigma_hat` (N/m); 0 runs the base PID.
    pub sigma_hat: f64,
    /// Model Coulomb level `fc_hat` (N).
    pub fc_hat: f64,
    /// Model shape factor (-).
    pub shape: f64,
}

impl Niasa {
    /// PID + NIASA with design time constant `tau_d` (s) and model `sigma_hat` (N/m),
    /// `fc_hat` (N), `shape` (-).
    pub fn new(pid: Pid, tau_d: f64, sigma_hat: f64, fc_hat: f64, shape: f64) -> Result<Self> {
        let n = Self {
            pid,
            tau_d,
            sigma_hat,
            fc_hat,
            shape,
        };
        n.validate()?;
        Ok(n)
    }

    /// The model friction.
    pub fn model(&self) -> Dahl {
        Dahl {
            sigma: self.sigma_hat,
            fc: self.fc_hat,
            shape: self.shape,
        }
    }
}

impl Compensator for Niasa {
    type Law<T: Real> = NiasaParams<T>;

    fn base(&self) -> &Pid {
        &self.pid
    }

    fn check(&self) -> Result<()> {
        positive("tau_d", self.tau_d, "s")?;
        Dahl::check(
            ("sigma_hat", self.sigma_hat),
            ("fc_hat", self.fc_hat),
            self.shape,
        )
    }

    fn law<T: Real>(
        &self,
        gains: &PidGains,
        lp: &Loop,
        start: &ControlStart,
    ) -> Result<NiasaParams<T>> {
        self.model()
            .state_named("start.friction_model", start.friction_model)?;
        NiasaParams::new(
            gains,
            lp,
            self.tau_d,
            self.sigma_hat,
            self.fc_hat,
            self.shape,
        )
        .map_err(refused)
    }

    #[inline(always)]
    fn vector_law<'a>(
        law: &'a NiasaParams<f64>,
        state: &'a mut NiasaState<f64>,
    ) -> Option<VectorLaw<'a>> {
        Some(VectorLaw::Niasa(law, state))
    }
}
