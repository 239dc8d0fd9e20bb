//! A friction observer with pre-sliding memory: a Maxwell-slip model driven by the measured
//! increment plus `T · gain · e`, its force added to the PID's output (niasa-core's
//! `control/friction_observer.rs`).

use crate::error::{finite, non_negative, Result};
use crate::input::{Measurement, Sensor};
use crate::maxwell_slip::{MaxwellSlipParams, MaxwellSlipState};
use crate::pid::{Loop, PidCore, PidGains, PidParams};
use crate::{Law, Real, Start};

/// Friction observer coefficients.
#[derive(Debug, Clone, Copy, PartialEq)]
#[repr(C)]
pub struct FrictionObserverParams<T> {
    /// The base PID.
    pub pid: PidParams<T>,
    /// `gain · T` [-].
    pub gain_t: T,
    /// The observer's model.
    pub model: MaxwellSlipParams<T>,
}

/// Friction observer state.
#[derive(Debug, Clone, Copy, PartialEq)]
#[repr(C)]
pub struct FrictionObserverState<T> {
    /// The encoder's memory.
    pub sensor: Sensor<T>,
    /// The PID's state.
    pub pid: PidCore<T>,
    /// The model's state.
    pub model: MaxwellSlipState<T>,
}

impl<T: Real> FrictionObserverParams<T> {
    /// Model elements `stiffness` [N/m], `slip_force` (N) and correction gain `gain` [1/s].
    pub fn new(
        gains: &PidGains,
        lp: &Loop,
        stiffness: &[f64],
        slip_force: &[f64],
        gain: f64,
    ) -> Result<Self> {
        let pid = PidParams::new(gains, lp)?;
        let model = MaxwellSlipParams::new(stiffness, slip_force)?;
        non_negative("gain", gain, "1/s")?;
        finite("gain", gain, "1/s")?;
        Ok(Self {
            pid,
            gain_t: T::from_f64(gain * lp.period),
            model,
        })
    }

    /// The model friction F̂ (N) of `state`.
    pub fn model_force(&self, state: &FrictionObserverState<T>) -> T {
        self.model.force(&state.model)
    }
}

impl<T: Real> Law<T> for FrictionObserverParams<T> {
    law_parts!(FrictionObserverState);

    fn start(&self, start: &Start<T>) -> Result<FrictionObserverState<T>> {
        start.validate()?;
        Ok(FrictionObserverState {
            sensor: start.sensor(self.pid.resolution),
            pid: self.pid.core(start),
            model: self.model.state(start.friction_model)?,
        })
    }

    #[inline(always)]
    fn model_force(&self, state: &FrictionObserverState<T>) -> T {
        self.model.force(&state.model)
    }

    #[inline(always)]
    fn step(
        &self,
        s: &mut FrictionObserverState<T>,
        m: &Measurement<T>,
        vff: T,
        aff: T,
        sff: T,
    ) -> T {
        let e = m.error;
        self.model.advance(&mut s.model, m.step + self.gain_t * e);
        self.pid.step(&mut s.pid, e, self.pid.ki_t, vff, aff, sff) + self.model.force(&s.model)
    }
}
