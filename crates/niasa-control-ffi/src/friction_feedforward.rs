//! The C ABI of friction feedforward: f64 and f32.

use niasa_control::{
    FeedforwardDrive, FeedforwardModel, FrictionFeedforwardParams, FrictionFeedforwardState,
    InvalidParameter, Reference,
};

use crate::friction_observer::elements_of;
use crate::{init, reset, step, NiasaLoop, NiasaPidGains};

/// The model of C's integer `model` (0 Dahl, 1 Maxwell-slip).
fn model_of(model: u32) -> Result<FeedforwardModel, InvalidParameter> {
    match model {
        0 => Ok(FeedforwardModel::Dahl),
        1 => Ok(FeedforwardModel::MaxwellSlip),
        _ => Err(InvalidParameter {
            name: "model",
            value: f64::NAN,
            unit: "",
            reason: "must be 0 (Dahl) or 1 (Maxwell-slip)",
        }),
    }
}

/// The drive of C's integer `drive` (0 measured, 1 reference).
fn drive_of(drive: u32) -> Result<FeedforwardDrive, InvalidParameter> {
    match drive {
        0 => Ok(FeedforwardDrive::Measured),
        1 => Ok(FeedforwardDrive::Reference),
        _ => Err(InvalidParameter {
            name: "drive",
            value: f64::NAN,
            unit: "",
            reason: "must be 0 (measured) or 1 (reference)",
        }),
    }
}

/// The coefficients of `model` on `drive`: the Dahl model's `sigma`, `fc`, `shape`, or the
/// Maxwell-slip elements (`None`: a null element pointer).
#[allow(clippy::too_many_arguments)]
fn params_of<T: niasa_control::Real>(
    gains: &NiasaPidGains,
    lp: &NiasaLoop,
    model: u32,
    drive: u32,
    (sigma, fc, shape): (f64, f64, f64),
    elements: Option<(&[f64], &[f64])>,
) -> Result<FrictionFeedforwardParams<T>, InvalidParameter> {
    let drive = drive_of(drive)?;
    match model_of(model)? {
        FeedforwardModel::Dahl => {
            FrictionFeedforwardParams::dahl(gains, lp, drive, sigma, fc, shape)
        }
        FeedforwardModel::MaxwellSlip => {
            // A null element pointer was refused before (a status of -1).
            let (k, f) = elements.unwrap_or((&[], &[]));
            FrictionFeedforwardParams::maxwell_slip(gains, lp, drive, k, f)
        }
    }
}

/// Per-sample coefficients of friction feedforward, f64 (fill with `niasa_friction_feedforward_f64_init` or an exported
/// initialiser).
pub type niasa_friction_feedforward_f64_params = FrictionFeedforwardParams<f64>;
/// Running state of friction feedforward, f64 (caller-allocated; set with `niasa_friction_feedforward_f64_reset`).
pub type niasa_friction_feedforward_f64_state = FrictionFeedforwardState<f64>;

/// The coefficients from SI gains `gains` and loop `lp`, and:
/// * `model`: 0 a Dahl model of stiffness `sigma` [N/m] (0: no model), Coulomb level `fc` (N)
///   and shape `shape` [-]; 1 a Maxwell-slip model of element stiffnesses `stiffness` [N/m]
///   and slip forces `slip_force` (N), `elements` (1 to 32) of each (the other model's
///   arguments are not read: the element pointers may be null for a Dahl model)
/// * `drive`: what advances the model, 0 the measured increments, 1 the reference increments
///
/// Returns 0, or the status code of the first invalid parameter.
///
/// # Safety
/// `out`, `gains` and `lp` must be null or point to valid, aligned structs; for `model` 1,
/// `stiffness` and `slip_force` null or valid for `elements` doubles.
#[no_mangle]
#[allow(clippy::too_many_arguments)]
pub unsafe extern "C" fn niasa_friction_feedforward_f64_init(
    out: *mut niasa_friction_feedforward_f64_params,
    gains: *const NiasaPidGains,
    lp: *const NiasaLoop,
    model: u32,
    drive: u32,
    sigma: f64,
    fc: f64,
    shape: f64,
    stiffness: *const f64,
    slip_force: *const f64,
    elements: u32,
) -> i32 {
    let slices = elements_of(stiffness, slip_force, elements);
    if model == 1 && slices.is_none() {
        return crate::NULL_POINTER;
    }
    init(out, gains, lp, |g, l| {
        params_of(g, l, model, drive, (sigma, fc, shape), slices)
    })
}

/// A fresh state: reference `reference_m` (m), reading `counts` (counts), integral
/// `integral` (N), model friction `friction_model` (N). Returns 0 or a status code.
///
/// # Safety
/// `params` and `state` must be null or point to valid, aligned structs.
#[no_mangle]
pub unsafe extern "C" fn niasa_friction_feedforward_f64_reset(
    params: *const niasa_friction_feedforward_f64_params,
    state: *mut niasa_friction_feedforward_f64_state,
    reference_m: f64,
    counts: i64,
    integral: f64,
    friction_model: f64,
) -> i32 {
    let reference = Reference::Meters(reference_m);
    reset(params, state, reference, counts, integral, friction_model)
}

/// A fresh state with the reference `reference_counts` (counts) (otherwise as
/// `niasa_friction_feedforward_f64_reset`).
///
/// # Safety
/// `params` and `state` must be null or point to valid, aligned structs.
#[no_mangle]
pub unsafe extern "C" fn niasa_friction_feedforward_f64_reset_counts(
    params: *const niasa_friction_feedforward_f64_params,
    state: *mut niasa_friction_feedforward_f64_state,
    reference_counts: i64,
    counts: i64,
    integral: f64,
    friction_model: f64,
) -> i32 {
    let reference = Reference::Counts(reference_counts);
    reset(params, state, reference, counts, integral, friction_model)
}

/// One sample: the force command (N) for reference `reference_m` (m), measured position
/// `counts` (counts), feedforward velocity `vff` [m/s] and acceleration `aff` [m/s²] (NaN
/// for a null pointer).
///
/// # Safety
/// `params` and `state` must be null or point to valid, aligned structs.
#[no_mangle]
pub unsafe extern "C" fn niasa_friction_feedforward_f64_update(
    params: *const niasa_friction_feedforward_f64_params,
    state: *mut niasa_friction_feedforward_f64_state,
    reference_m: f64,
    counts: i64,
    vff: f64,
    aff: f64,
) -> f64 {
    let reference = Reference::Meters(reference_m);
    step(params, state, reference, counts, vff, aff)
}

/// One sample with the reference `reference_counts` (counts): the error formed in integer
/// counts (otherwise as `niasa_friction_feedforward_f64_update`).
///
/// # Safety
/// `params` and `state` must be null or point to valid, aligned structs.
#[no_mangle]
pub unsafe extern "C" fn niasa_friction_feedforward_f64_update_counts(
    params: *const niasa_friction_feedforward_f64_params,
    state: *mut niasa_friction_feedforward_f64_state,
    reference_counts: i64,
    counts: i64,
    vff: f64,
    aff: f64,
) -> f64 {
    let reference = Reference::Counts(reference_counts);
    step(params, state, reference, counts, vff, aff)
}

/// Per-sample coefficients of friction feedforward, f32 (fill with `niasa_friction_feedforward_f32_init` or an exported
/// initialiser).
pub type niasa_friction_feedforward_f32_params = FrictionFeedforwardParams<f32>;
/// Running state of friction feedforward, f32 (caller-allocated; set with `niasa_friction_feedforward_f32_reset`).
pub type niasa_friction_feedforward_f32_state = FrictionFeedforwardState<f32>;

/// The coefficients from SI gains `gains` and loop `lp`, and:
/// * `model`: 0 a Dahl model of stiffness `sigma` [N/m] (0: no model), Coulomb level `fc` (N)
///   and shape `shape` [-]; 1 a Maxwell-slip model of element stiffnesses `stiffness` [N/m]
///   and slip forces `slip_force` (N), `elements` (1 to 32) of each (the other model's
///   arguments are not read: the element pointers may be null for a Dahl model)
/// * `drive`: what advances the model, 0 the measured increments, 1 the reference increments
///
/// Returns 0, or the status code of the first invalid parameter.
///
/// # Safety
/// `out`, `gains` and `lp` must be null or point to valid, aligned structs; for `model` 1,
/// `stiffness` and `slip_force` null or valid for `elements` doubles.
#[no_mangle]
#[allow(clippy::too_many_arguments)]
pub unsafe extern "C" fn niasa_friction_feedforward_f32_init(
    out: *mut niasa_friction_feedforward_f32_params,
    gains: *const NiasaPidGains,
    lp: *const NiasaLoop,
    model: u32,
    drive: u32,
    sigma: f64,
    fc: f64,
    shape: f64,
    stiffness: *const f64,
    slip_force: *const f64,
    elements: u32,
) -> i32 {
    let slices = elements_of(stiffness, slip_force, elements);
    if model == 1 && slices.is_none() {
        return crate::NULL_POINTER;
    }
    init(out, gains, lp, |g, l| {
        params_of(g, l, model, drive, (sigma, fc, shape), slices)
    })
}

/// A fresh state: reference `reference_m` (m), reading `counts` (counts), integral
/// `integral` (N), model friction `friction_model` (N). Returns 0 or a status code.
///
/// # Safety
/// `params` and `state` must be null or point to valid, aligned structs.
#[no_mangle]
pub unsafe extern "C" fn niasa_friction_feedforward_f32_reset(
    params: *const niasa_friction_feedforward_f32_params,
    state: *mut niasa_friction_feedforward_f32_state,
    reference_m: f32,
    counts: i64,
    integral: f32,
    friction_model: f32,
) -> i32 {
    let reference = Reference::Meters(reference_m);
    reset(params, state, reference, counts, integral, friction_model)
}

/// A fresh state with the reference `reference_counts` (counts) (otherwise as
/// `niasa_friction_feedforward_f32_reset`).
///
/// # Safety
/// `params` and `state` must be null or point to valid, aligned structs.
#[no_mangle]
pub unsafe extern "C" fn niasa_friction_feedforward_f32_reset_counts(
    params: *const niasa_friction_feedforward_f32_params,
    state: *mut niasa_friction_feedforward_f32_state,
    reference_counts: i64,
    counts: i64,
    integral: f32,
    friction_model: f32,
) -> i32 {
    let reference = Reference::Counts(reference_counts);
    reset(params, state, reference, counts, integral, friction_model)
}

/// One sample: the force command (N) for reference `reference_m` (m), measured position
/// `counts` (counts), feedforward velocity `vff` [m/s] and acceleration `aff` [m/s²] (NaN
/// for a null pointer).
///
/// # Safety
/// `params` and `state` must be null or point to valid, aligned structs.
#[no_mangle]
pub unsafe extern "C" fn niasa_friction_feedforward_f32_update(
    params: *const niasa_friction_feedforward_f32_params,
    state: *mut niasa_friction_feedforward_f32_state,
    reference_m: f32,
    counts: i64,
    vff: f32,
    aff: f32,
) -> f32 {
    let reference = Reference::Meters(reference_m);
    step(params, state, reference, counts, vff, aff)
}

/// One sample with the reference `reference_counts` (counts): the error formed in integer
/// counts (otherwise as `niasa_friction_feedforward_f32_update`).
///
/// # Safety
/// `params` and `state` must be null or point to valid, aligned structs.
#[no_mangle]
pub unsafe extern "C" fn niasa_friction_feedforward_f32_update_counts(
    params: *const niasa_friction_feedforward_f32_params,
    state: *mut niasa_friction_feedforward_f32_state,
    reference_counts: i64,
    counts: i64,
    vff: f32,
    aff: f32,
) -> f32 {
    let reference = Reference::Counts(reference_counts);
    step(params, state, reference, counts, vff, aff)
}
