//! PID + NIASA (paper eq. 4): the integral gain follows the Dahl model,
//! `I[k] = I[k-1] + T (kI + slope[k]/tau_d) e[k]`, the model driven by the measured increments
//! and its slope taken after this sample's update (niasa-core's `control/niasa.rs`).

use crate::error::{positive, Result};
use crate::input::{Measurement, Sensor};
use crate::pid::{Loop, PidCore, PidGains, PidParams};
use crate::{DahlParams, DahlState, Law, Real, Start};

/// PID + NIASA coefficients.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
#[repr(C)]
pub struct NiasaParams<T> {
    /// The base PID.
    pub pid: PidParams<T>,
    /// `T / tau_d` [-].
    pub slope_t: T,
    /// The model.
    pub model: DahlParams<T>,
}

/// PID + NIASA state.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
#[repr(C)]
pub struct NiasaState<T> {
    /// The encoder's memory.
    pub sensor: Sensor<T>,
    /// The PID's state.
    pub pid: PidCore<T>,
    /// The model's state.
    pub model: DahlState<T>,
}

impl<T: Real> NiasaParams<T> {
    /// PID + NIASA with design time constant `tau_d` (s) and model `sigma_hat` [N/m], `fc_hat`
    /// (N), `shape` [-].
    pub fn new(
        gains: &PidGains,
        lp: &Loop,
        tau_d: f64,
        sigma_hat: f64,
        fc_hat: f64,
        shape: f64,
    ) -> Result<Self> {
        let pid = PidParams::new(gains, lp)?;
        positive("tau_d", tau_d, "s")?;
        Ok(Self {
            pid,
            slope_t: T::from_f64(lp.period / tau_d),
            model: DahlParams::new(sigma_hat, fc_hat, shape)?,
        })
    }

    /// The model friction F̂ (N) of `state`.
    pub fn model_force(&self, state: &NiasaState<T>) -> T {
        self.model.force(&state.model)
    }
}

impl<T: Real> Law<T> for NiasaParams<T> {
    law_parts!(NiasaState);

    fn start(&self, start: &Start<T>) -> Result<NiasaState<T>> {
        start.validate()?;
        Ok(NiasaState {
            sensor: start.sensor(self.pid.resolution),
            pid: self.pid.core(start),
            model: self.model.state(start.friction_model)?,
        })
    }

    #[inline(always)]
    fn model_force(&self, state: &NiasaState<T>) -> T {
        self.model.force(&state.model)
    }

    #[inline(always)]
    fn step(&self, s: &mut NiasaState<T>, m: &Measurement<T>, vff: T, aff: T, sff: T) -> T {
        self.model.move_by(&mut s.model, m.step);
        let gain_t = self.pid.ki_t + self.slope_t * self.model.slope(&s.model);
        self.pid.step(&mut s.pid, m.error, gain_t, vff, aff, sff)
    }
}
