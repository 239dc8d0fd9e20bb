//! The C ABI of the NPID: f64 and f32.

use niasa_control::{NpidParams, PidState, Reference};

use crate::{init, reset, step, NiasaLoop, NiasaPidGains};

/// Per-sample coefficients of the NPID, f64 (fill with `niasa_npid_f64_init` or an exported
/// initialiser).
pub type niasa_npid_f64_params = NpidParams<f64>;
/// Running state of the NPID, f64 (caller-allocated; set with `niasa_npid_f64_reset`).
pub type niasa_npid_f64_state = PidState<f64>;

/// The coefficients from SI gains `gains` and loop `lp`, and:
/// * `band`: error band (m)
/// * `gain`: factor on kI at zero error [-]
///
/// Returns 0, or the status code of the first invalid parameter.
///
/// # Safety
/// `out`, `gains` and `lp` must be null or point to valid, aligned structs.
#[no_mangle]
pub unsafe extern "C" fn niasa_npid_f64_init(
    out: *mut niasa_npid_f64_params,
    gains: *const NiasaPidGains,
    lp: *const NiasaLoop,
    band: f64,
    gain: f64,
) -> i32 {
    init(out, gains, lp, |g, l| NpidParams::new(g, l, band, gain))
}

/// A fresh state: reference `reference_m` (m), reading `counts` (counts), integral
/// `integral` (N), model friction `friction_model` (N). Returns 0 or a status code.
///
/// # Safety
/// `params` and `state` must be null or point to valid, aligned structs.
#[no_mangle]
pub unsafe extern "C" fn niasa_npid_f64_reset(
    params: *const niasa_npid_f64_params,
    state: *mut niasa_npid_f64_state,
    reference_m: f64,
    counts: i64,
    integral: f64,
    friction_model: f64,
) -> i32 {
    let reference = Reference::Meters(reference_m);
    reset(params, state, reference, counts, integral, friction_model)
}

/// A fresh state with the reference `reference_counts` (counts) (otherwise as
/// `niasa_npid_f64_reset`).
///
/// # Safety
/// `params` and `state` must be null or point to valid, aligned structs.
#[no_mangle]
pub unsafe extern "C" fn niasa_npid_f64_reset_counts(
    params: *const niasa_npid_f64_params,
    state: *mut niasa_npid_f64_state,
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
pub unsafe extern "C" fn niasa_npid_f64_update(
    params: *const niasa_npid_f64_params,
    state: *mut niasa_npid_f64_state,
    reference_m: f64,
    counts: i64,
    vff: f64,
    aff: f64,
) -> f64 {
    let reference = Reference::Meters(reference_m);
    step(params, state, reference, counts, vff, aff)
}

/// One sample with the reference `reference_counts` (counts): the error formed in integer
/// counts (otherwise as `niasa_npid_f64_update`).
///
/// # Safety
/// `params` and `state` must be null or point to valid, aligned structs.
#[no_mangle]
pub unsafe extern "C" fn niasa_npid_f64_update_counts(
    params: *const niasa_npid_f64_params,
    state: *mut niasa_npid_f64_state,
    reference_counts: i64,
    counts: i64,
    vff: f64,
    aff: f64,
) -> f64 {
    let reference = Reference::Counts(reference_counts);
    step(params, state, reference, counts, vff, aff)
}

/// Per-sample coefficients of the NPID, f32 (fill with `niasa_npid_f32_init` or an exported
/// initialiser).
pub type niasa_npid_f32_params = NpidParams<f32>;
/// Running state of the NPID, f32 (caller-allocated; set with `niasa_npid_f32_reset`).
pub type niasa_npid_f32_state = PidState<f32>;

/// The coefficients from SI gains `gains` and loop `lp`, and:
/// * `band`: error band (m)
/// * `gain`: factor on kI at zero error [-]
///
/// Returns 0, or the status code of the first invalid parameter.
///
/// # Safety
/// `out`, `gains` and `lp` must be null or point to valid, aligned structs.
#[no_mangle]
pub unsafe extern "C" fn niasa_npid_f32_init(
    out: *mut niasa_npid_f32_params,
    gains: *const NiasaPidGains,
    lp: *const NiasaLoop,
    band: f64,
    gain: f64,
) -> i32 {
    init(out, gains, lp, |g, l| NpidParams::new(g, l, band, gain))
}

/// A fresh state: reference `reference_m` (m), reading `counts` (counts), integral
/// `integral` (N), model friction `friction_model` (N). Returns 0 or a status code.
///
/// # Safety
/// `params` and `state` must be null or point to valid, aligned structs.
#[no_mangle]
pub unsafe extern "C" fn niasa_npid_f32_reset(
    params: *const niasa_npid_f32_params,
    state: *mut niasa_npid_f32_state,
    reference_m: f32,
    counts: i64,
    integral: f32,
    friction_model: f32,
) -> i32 {
    let reference = Reference::Meters(reference_m);
    reset(params, state, reference, counts, integral, friction_model)
}

/// A fresh state with the reference `reference_counts` (counts) (otherwise as
/// `niasa_npid_f32_reset`).
///
/// # Safety
/// `params` and `state` must be null or point to valid, aligned structs.
#[no_mangle]
pub unsafe extern "C" fn niasa_npid_f32_reset_counts(
    params: *const niasa_npid_f32_params,
    state: *mut niasa_npid_f32_state,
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
pub unsafe extern "C" fn niasa_npid_f32_update(
    params: *const niasa_npid_f32_params,
    state: *mut niasa_npid_f32_state,
    reference_m: f32,
    counts: i64,
    vff: f32,
    aff: f32,
) -> f32 {
    let reference = Reference::Meters(reference_m);
    step(params, state, reference, counts, vff, aff)
}

/// One sample with the reference `reference_counts` (counts): the error formed in integer
/// counts (otherwise as `niasa_npid_f32_update`).
///
/// # Safety
/// `params` and `state` must be null or point to valid, aligned structs.
#[no_mangle]
pub unsafe extern "C" fn niasa_npid_f32_update_counts(
    params: *const niasa_npid_f32_params,
    state: *mut niasa_npid_f32_state,
    reference_counts: i64,
    counts: i64,
    vff: f32,
    aff: f32,
) -> f32 {
    let reference = Reference::Counts(reference_counts);
    step(params, state, reference, counts, vff, aff)
}
