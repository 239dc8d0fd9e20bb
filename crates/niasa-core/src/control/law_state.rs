//! The one adapter between the loop's [`ControlState`] and niasa-control's laws: every law of
//! the family but friction feedforward and the external law runs its per-sample arithmetic in
//! niasa-control (one source of truth, the code a drive runs), fed in f64 from the loop's metres.
//!
//! The loop measures in metres (a stage may have no encoder), so the adapter forms the crate's
//! [`niasa_control::Measurement`] with [`niasa_control::Sensor::read_meters`]: the error `reference - measured` and the
//! increment `measured - previous`, the operations and order of niasa-core's laws before they
//! moved, so results are bit for bit those of the laws written here (the golden digests hold).

use niasa_control::{InvalidParameter, Law, Loop, PidCore, Reference, Start};

use super::{ControlStart, ControlState};
use crate::error::NiasaError;

/// A niasa-control law `L` (its coefficients) and its running state, fed metres in f64.
#[derive(Clone, Copy)]
pub struct LawState<L: Law<f64>> {
    law: L,
    state: L::State,
}

impl<L: Law<f64> + std::fmt::Debug> std::fmt::Debug for LawState<L>
where
    L::State: std::fmt::Debug,
{
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("LawState")
            .field("law", &self.law)
            .field("state", &self.state)
            .finish()
    }
}

impl<L: Law<f64>> LawState<L> {
    /// A fresh state of `law` at the loop's `start`.
    pub fn new(law: L, start: &ControlStart) -> crate::error::Result<Self> {
        let state = law.start(&start_in_meters(start)).map_err(refused)?;
        Ok(Self { law, state })
    }

    /// The law's coefficients.
    pub fn law(&self) -> &L {
        &self.law
    }

    /// The law's running state.
    pub fn state(&self) -> &L::State {
        &self.state
    }

    /// The base PID's running state (integral, derivative, previous error).
    pub fn pid(&self) -> &PidCore<f64> {
        L::pid(&self.state)
    }
}

impl<L> ControlState for LawState<L>
where
    L: Law<f64> + std::fmt::Debug + Send + Sync,
    L::State: std::fmt::Debug + Send + Sync,
{
    #[inline(always)]
    fn step(&mut self, reference: f64, vff: f64, aff: f64, sff: f64, measured: f64) -> f64 {
        let m = L::sensor(&mut self.state).read_meters(reference, measured);
        self.law.step(&mut self.state, &m, vff, aff, sff)
    }

    #[inline(always)]
    fn feedforward(&self, vff: f64, aff: f64, sff: f64) -> f64 {
        self.law.base().feedforward(vff, aff, sff)
    }

    #[inline(always)]
    fn model_force(&self) -> f64 {
        self.law.model_force(&self.state)
    }

    #[inline(always)]
    fn integral(&self) -> f64 {
        L::pid(&self.state).integral
    }
}

/// The crate's start for the loop's `start`: the reference and the measured position in metres
/// (no counts), the integral and the model friction.
pub fn start_in_meters(start: &ControlStart) -> Start<f64> {
    Start {
        reference: Reference::Meters(start.reference),
        counts: 0,
        measured: Some(start.measured),
        integral: start.integral,
        friction_model: start.friction_model,
    }
}

/// The crate's loop constants: period `period` \[s\], force limit `force_limit` \[N\] and the
/// stage's encoder resolution \[m\]. The metre-fed laws never read the resolution; a stage
/// without an encoder (resolution 0) is given 1 m so that the crate's check (a drive needs an
/// encoder) passes.
pub fn control_loop(period: f64, force_limit: f64, resolution: f64) -> Loop {
    Loop {
        period,
        force_limit,
        resolution: if resolution > 0.0 { resolution } else { 1.0 },
    }
}

/// The core's error for a parameter niasa-control refused (the core checks every SI parameter
/// first, with its value; this names what only the crate checks, without a value).
pub fn refused(e: InvalidParameter) -> NiasaError {
    NiasaError::InvalidParameter {
        name: e.name,
        value: f64::NAN,
        unit: e.unit,
        reason: e.reason,
    }
}

/// Checks the loop's start as the core names it (with its value): the integral.
pub fn check_start(start: &ControlStart) -> crate::error::Result<()> {
    crate::error::finite("start.integrator", start.integral, "N").map(|_| ())
}

/// A fresh base-PID state of `pid` at `start`, for a law outside niasa-control that runs the
/// crate's PID (friction feedforward).
pub fn pid_start(
    pid: &niasa_control::PidParams<f64>,
    start: &ControlStart,
) -> crate::error::Result<PidCore<f64>> {
    check_start(start)?;
    Ok(pid.core(&start_in_meters(start)))
}
