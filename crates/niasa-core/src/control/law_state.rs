//! The one adapter between the loop's [`ControlState`] and niasa-control's laws: every law of
//! the family but the external law (and friction feedforward of a model niasa-control does not
//! carry) runs its per-sample arithmetic in
//! niasa-control (one source of truth, the code a drive runs), fed in f64 from the loop's metres.
//!
//! The loop measures in metres (a stage may have no encoder), so the adapter forms the crate's
//! [`niasa_control::Measurement`] with [`niasa_control::Sensor::read_meters`]: the error `reference - measured` and the
//! increment `measured - previous`, the operations and order of niasa-core's laws before they
//! moved, so results are bit for bit those of the laws written here (the golden digests hold).

use niasa_control::{
    InvalidParameter, Law, Loop, NiasaParams, NiasaState, PidCore, PidParams, PidState, Real,
    Reference, Start,
};

use super::{Compensator, ControlStart, ControlState};
use crate::error::{NiasaError, Result};

crate::choice::choice! {
    /// The floating-point precision a law of niasa-control runs in inside the loop.
    #[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
    pub enum Precision for "controller_precision" {
        /// f64 on the loop's metres: the simulator's own arithmetic (the golden results).
        #[default]
        F64 = "f64",
        /// niasa-control's f32 build fed as a drive feeds it: the reference and the reading in
        /// whole encoder counts (the error formed in integers, [`Reference::Counts`]), the
        /// feedforward inputs rounded to f32, the command widened back to f64. Needs an encoder.
        F32 = "f32",
    }
}

/// A law's f64 coefficients and state as the vector lanes run them (`crate::sim`'s lanes
/// engine, which has a whole-sample form of these two laws only; every other law, and these
/// in f32, runs on the loop's scalar lanes).
#[derive(Debug)]
pub enum VectorLaw<'a> {
    /// A plain PID.
    Pid(&'a PidParams<f64>, &'a mut PidState<f64>),
    /// PID + NIASA.
    Niasa(&'a NiasaParams<f64>, &'a mut NiasaState<f64>),
}

/// The f64 state of `C`'s law in niasa-control.
pub type State64<C> = <<C as Compensator>::Law<f64> as Law<f64>>::State;

/// The running state of a law `C` of niasa-control: its coefficients and state, in f64 fed
/// metres, or in f32 fed counts.
#[derive(Clone, Copy)]
pub enum LawState<C: Compensator> {
    /// The f64 law on metres.
    F64 {
        /// Coefficients.
        law: C::Law<f64>,
        /// State.
        state: <C::Law<f64> as Law<f64>>::State,
    },
    /// The f32 law on counts.
    F32 {
        /// Coefficients.
        law: C::Law<f32>,
        /// State.
        state: <C::Law<f32> as Law<f32>>::State,
        /// `1 / encoder_resolution` \[counts/m\].
        inv_resolution: f64,
    },
}

impl<C: Compensator> std::fmt::Debug for LawState<C> {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            Self::F64 { law, state } => f
                .debug_struct("LawState::F64")
                .field("law", law)
                .field("state", state)
                .finish(),
            Self::F32 { law, state, .. } => f
                .debug_struct("LawState::F32")
                .field("law", law)
                .field("state", state)
                .finish(),
        }
    }
}

/// The whole number of counts nearest `x / resolution` (`x · inv_resolution`), as the
/// simulator's quantiser rounds (ties to even).
#[inline(always)]
pub fn counts(x: f64, inv_resolution: f64) -> i64 {
    (x * inv_resolution).round_ties_even() as i64
}

impl<C: Compensator> LawState<C> {
    /// A fresh state of `compensator`'s law (checked by the caller) at period `period` \[s\],
    /// force limit `force_limit` \[N\], at the loop's `start`, in `start.precision`.
    pub fn new(
        compensator: &C,
        period: f64,
        force_limit: f64,
        start: &ControlStart,
    ) -> Result<Self> {
        check_start(start)?;
        let lp = control_loop(period, force_limit, start.resolution);
        let (gains, ksff) = (compensator.base().gains(), compensator.base().ksff);
        match start.precision {
            Precision::F64 => {
                let law = with_snap(compensator.law::<f64>(&gains, &lp, start)?, ksff)?;
                let state = law.start(&start_in_meters(start)).map_err(refused)?;
                Ok(Self::F64 { law, state })
            }
            Precision::F32 => {
                if start.resolution.is_nan() || start.resolution <= 0.0 {
                    return Err(NiasaError::Inconsistent {
                        name: "controller_precision",
                        reason: "\"f32\" runs the law on encoder counts, as a drive does: the \
                                 stage needs an encoder (encoder_resolution > 0)"
                            .into(),
                    });
                }
                let law = with_snap(compensator.law::<f32>(&gains, &lp, start)?, ksff)?;
                let inv_resolution = 1.0 / start.resolution;
                let state = law
                    .start(&Start {
                        reference: Reference::Counts(counts(start.reference, inv_resolution)),
                        counts: counts(start.measured, inv_resolution),
                        measured: None,
                        integral: start.integral as f32,
                        friction_model: start.friction_model as f32,
                    })
                    .map_err(refused)?;
                Ok(Self::F32 {
                    law,
                    state,
                    inv_resolution,
                })
            }
        }
    }

    /// The base PID's running state in f64 (integral, derivative, previous error).
    pub fn pid(&self) -> PidCore<f64> {
        match self {
            Self::F64 { state, .. } => *C::Law::<f64>::pid(state),
            Self::F32 { state, .. } => {
                let p = C::Law::<f32>::pid(state);
                PidCore {
                    integral: p.integral as f64,
                    derivative: p.derivative as f64,
                    prev_error: p.prev_error as f64,
                }
            }
        }
    }

    /// The f64 law's coefficients and state (`None` in f32).
    pub fn f64(&self) -> Option<(&C::Law<f64>, &State64<C>)> {
        match self {
            Self::F64 { law, state } => Some((law, state)),
            Self::F32 { .. } => None,
        }
    }
}

/// `law` with the base PID's snap feedforward `ksff` \[N·s⁴/m\].
fn with_snap<T: Real, L: Law<T>>(mut law: L, ksff: f64) -> Result<L> {
    *law.base_mut() = law.base().snap(ksff).map_err(refused)?;
    Ok(law)
}

impl<C: Compensator> ControlState for LawState<C> {
    #[inline(always)]
    fn step(&mut self, reference: f64, vff: f64, aff: f64, sff: f64, measured: f64) -> f64 {
        match self {
            Self::F64 { law, state } => {
                let m = C::Law::<f64>::sensor(state).read_meters(reference, measured);
                law.step(state, &m, vff, aff, sff)
            }
            Self::F32 {
                law,
                state,
                inv_resolution,
            } => f32_step::<C>(
                law,
                state,
                *inv_resolution,
                [reference, vff, aff, sff, measured],
            ),
        }
    }

    #[inline(always)]
    fn feedforward(&self, vff: f64, aff: f64, sff: f64) -> f64 {
        match self {
            Self::F64 { law, .. } => law.base().feedforward(vff, aff, sff),
            Self::F32 { law, .. } => {
                f64::from(law.base().feedforward(vff as f32, aff as f32, sff as f32))
            }
        }
    }

    #[inline(always)]
    fn model_force(&self) -> f64 {
        match self {
            Self::F64 { law, state } => law.model_force(state),
            Self::F32 { law, state, .. } => f64::from(law.model_force(state)),
        }
    }

    #[inline(always)]
    fn vector_law(&mut self) -> Option<VectorLaw<'_>> {
        match self {
            Self::F64 { law, state } => C::vector_law(law, state),
            Self::F32 { .. } => None,
        }
    }

    #[inline(always)]
    fn integral(&self) -> f64 {
        match self {
            Self::F64 { state, .. } => C::Law::<f64>::pid(state).integral,
            Self::F32 { state, .. } => f64::from(C::Law::<f32>::pid(state).integral),
        }
    }
}

/// One f32 sample, out of line (the f64 loop keeps its code): `[reference, vff, aff, sff,
/// measured]` in SI, the reference and the reading rounded to whole counts.
#[inline(never)]
fn f32_step<C: Compensator>(
    law: &C::Law<f32>,
    state: &mut <C::Law<f32> as Law<f32>>::State,
    inv_resolution: f64,
    [reference, vff, aff, sff, measured]: [f64; 5],
) -> f64 {
    let r = Reference::Counts(counts(reference, inv_resolution));
    let m = C::Law::<f32>::sensor(state).read(
        r,
        counts(measured, inv_resolution),
        law.base().resolution,
    );
    f64::from(law.step(state, &m, vff as f32, aff as f32, sff as f32))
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

/// The core's error for a parameter niasa-control refused (with its value where the crate's
/// check has one: the number checks are the crate's, `crate::error` delegates to them).
pub fn refused(e: InvalidParameter) -> NiasaError {
    e.into()
}

/// Checks the loop's start as the core names it (with its value): the integral.
pub fn check_start(start: &ControlStart) -> crate::error::Result<()> {
    crate::error::finite("start.integrator", start.integral, "N").map(|_| ())
}

/// Refuses `start.precision` f32 for a law that runs in f64 only, saying `why`.
pub fn only_f64(start: &ControlStart, why: &'static str) -> Result<()> {
    match start.precision {
        Precision::F64 => Ok(()),
        Precision::F32 => Err(NiasaError::Inconsistent {
            name: "controller_precision",
            reason: format!("\"f32\" is not available for this law: {why}"),
        }),
    }
}

/// A fresh base-PID state of `pid` at `start`, for a law outside niasa-control that runs the
/// crate's PID (the tests' reference path of friction feedforward).
#[cfg(test)]
pub fn pid_start(
    pid: &niasa_control::PidParams<f64>,
    start: &ControlStart,
) -> crate::error::Result<PidCore<f64>> {
    check_start(start)?;
    Ok(pid.core(&start_in_meters(start)))
}
