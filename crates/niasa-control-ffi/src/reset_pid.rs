//! The C ABI of the reset PID: f64 and f32.

use niasa_control::{Reference, ResetPidParams, ResetPidState};

use crate::{init, reset, step, NiasaLoop, NiasaPidGains};

/// Per-sample coefficients of the reset PID, f64 (fill with `niasa_reset_pid_f64_init` or an exported
/// initialiser).
pub type niasa_reset_pid_f64_params = ResetPidParams<f64>;
/// Running state of the reset PID, f64 (caller-allocated; set with `niasa_reset_pid_f64_reset`).
pub type niasa_reset_pid_f64_state = ResetPidState<f64>;

/// The coefficients from SI gains `gains` and loop `lp`, and:
/// * `band`: error band (m)
/// * `mode`: 0 every crossing, 1 dwell, 2 once per move
/// * `dwell`: least time between resets (s)
/// * `fraction`: share of the integral a reset removes [-]
///
/// Returns 0, or the status code of the first invalid parameter.
///
/// # Safety
/// `out`, `gains` and `lp` must be null or point to valid, aligned structs.
#[no_mangle]
pub unsafe extern "C" fn niasa_reset_pid_f64_init(
    out: *mut niasa_reset_pid_f64_params,
    gains: *const NiasaPidGains,
    lp: *const NiasaLoop,
    band: f64,
    mode: u32,
    dwell: f64,
    fraction: f64,
) -> i32 {
    init(out, gains, lp, |g, l| {
        ResetPidParams::new(g, l, band, crate::reset_mode(mode)?, dwell, fraction)
    })
}

/// A fresh state: reference `reference_m` (m), reading `counts` (counts), integral
/// `integral` (N), model friction `friction_model` (N). Returns 0 or a status code.
///
/// # Safety
/// `params` and `state` must be null or point to valid, aligned structs.
#[no_mangle]
pub unsafe extern "C" fn niasa_reset_pid_f64_reset(
    params: *const niasa_reset_pid_f64_params,
    state: *mut niasa_reset_pid_f64_state,
    reference_m: f64,
    counts: i64,
    integral: f64,
    friction_model: f64,
) -> i32 {
    let reference = Reference::Meters(reference_m);
    reset(params, state, reference, counts, integral, friction_model)
}

/// A fresh state with the reference `reference_counts` (counts) (otherwise as
/// `niasa_reset_pid_f64_reset`).
///
/// # Safety
/// `params` and `state` must be null or point to valid, aligned structs.
#[no_mangle]
pub unsafe extern "C" fn niasa_reset_pid_f64_reset_counts(
    params: *const niasa_reset_pid_f64_params,
    state: *mut niasa_reset_pid_f64_state,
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
pub unsafe extern "C" fn niasa_reset_pid_f64_update(
    params: *const niasa_reset_pid_f64_params,
    state: *mut niasa_reset_pid_f64_state,
    reference_m: f64,
    counts: i64,
    vff: f64,
    aff: f64,
) -> f64 {
    let reference = Reference::Meters(reference_m);
    step(params, state, reference, counts, vff, aff)
}

/// One sample with the reference `reference_counts` (counts): the error formed in integer
/// counts (otherwise as `niasa_reset_pid_f64_update`).
///
/// # Safety
/// `params` and `state` must be null or point to valid, aligned structs.
#[no_mangle]
pub unsafe extern "C" fn niasa_reset_pid_f64_update_counts(
    params: *const niasa_reset_pid_f64_params,
    state: *mut niasa_reset_pid_f64_state,
    reference_counts: i64,
    counts: i64,
    vff: f64,
    aff: f64,
) -> f64 {
    let reference = Reference::Counts(reference_counts);
    step(params, state, reference, counts, vff, aff)
}

/// Per-sample coefficients of the reset PID, f32 (fill with `niasa_reset_pid_f32_init` or an exported
/// initialiser).
pub type niasa_reset_pid_f32_params = ResetPidParams<f32>;
/// Running state of the reset PID, f32 (caller-allocated; set with `niasa_reset_pid_f32_reset`).
pub type niasa_reset_pid_f32_state = ResetPidState<f32>;

/// The coefficients from SI gains `gains` and loop `lp`, and:
/// * `band`: error band (m)
/// * `mode`: 0 every crossing, 1 dwell, 2 once per move
/// * `dwell`: least time between resets (s)
/// * `fraction`: share of the integral a reset removes [-]
///
/// Returns 0, or the status code of the first invalid parameter.
///
/// # Safety
/// `out`, `gains` and `lp` must be null or point to valid, aligned structs.
#[no_mangle]
pub unsafe extern "C" fn niasa_reset_pid_f32_init(
    out: *mut niasa_reset_pid_f32_params,
    gains: *const NiasaPidGains,
    lp: *const NiasaLoop,
    band: f64,
    mode: u32,
    dwell: f64,
    fraction: f64,
) -> i32 {
    init(out, gains, lp, |g, l| {
        ResetPidParams::new(g, l, band, crate::reset_mode(mode)?, dwell, fraction)
    })
}

/// A fresh state: reference `reference_m` (m), reading `counts` (counts), integral
/// `integral` (N), model friction `friction_model` (N). Returns 0 or a status code.
///
/// # Safety
/// `params` and `state` must be null or point to valid, aligned structs.
#[no_mangle]
pub unsafe extern "C" fn niasa_reset_pid_f32_reset(
    params: *const niasa_reset_pid_f32_params,
    state: *mut niasa_reset_pid_f32_state,
    reference_m: f32,
    counts: i64,
    integral: f32,
    friction_model: f32,
) -> i32 {
    let reference = Reference::Meters(reference_m);
    reset(params, state, reference, counts, integral, friction_model)
}

/// A fresh state with the reference `reference_counts` (counts) (otherwise as
/// `niasa_reset_pid_f32_reset`).
///
/// # Safety
/// `params` and `state` must be null or point to valid, aligned structs.
#[no_mangle]
pub unsafe extern "C" fn niasa_reset_pid_f32_reset_counts(
    params: *const niasa_reset_pid_f32_params,
    state: *mut niasa_reset_pid_f32_state,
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
pub unsafe extern "C" fn niasa_reset_pid_f32_update(
    params: *const niasa_reset_pid_f32_params,
    state: *mut niasa_reset_pid_f32_state,
    reference_m: f32,
    counts: i64,
    vff: f32,
    aff: f32,
) -> f32 {
    let reference = Reference::Meters(reference_m);
    step(params, state, reference, counts, vff, aff)
}

/// One sample with the reference `reference_counts` (counts): the error formed in integer
/// counts (otherwise as `niasa_reset_pid_f32_update`).
///
/// # Safety
/// `params` and `state` must be null or point to valid, aligned structs.
#[no_mangle]
pub unsafe extern "C" fn niasa_reset_pid_f32_update_counts(
    params: *const niasa_reset_pid_f32_params,
    state: *mut niasa_reset_pid_f32_state,
    reference_counts: i64,
    counts: i64,
    vff: f32,
    aff: f32,
) -> f32 {
    let reference = Reference::Counts(reference_counts);
    step(params, state, reference, counts, vff, aff)
}
