//! The C ABI of the friction observer: f64 and f32.

use niasa_control::{FrictionObserverParams, FrictionObserverState, Reference};

use crate::{init, reset, step, NiasaLoop, NiasaPidGains};

/// The element arrays as slices (None for a null pointer); more than 32 elements are passed
/// on as 33 so that the law refuses them.
///
/// # Safety
/// `stiffness` and `slip_force` null or valid for `elements` doubles.
pub(crate) unsafe fn elements_of<'a>(
    stiffness: *const f64,
    slip_force: *const f64,
    elements: u32,
) -> Option<(&'a [f64], &'a [f64])> {
    if stiffness.is_null() || slip_force.is_null() {
        return None;
    }
    let n = (elements as usize).min(33);
    Some((
        core::slice::from_raw_parts(stiffness, n),
        core::slice::from_raw_parts(slip_force, n),
    ))
}

/// Per-sample coefficients of the friction observer, f64 (fill with `niasa_friction_observer_f64_init` or an exported
/// initialiser).
pub type niasa_friction_observer_f64_params = FrictionObserverParams<f64>;
/// Running state of the friction observer, f64 (caller-allocated; set with `niasa_friction_observer_f64_reset`).
pub type niasa_friction_observer_f64_state = FrictionObserverState<f64>;

/// The coefficients from SI gains `gains` and loop `lp`, and:
/// * `stiffness`, `slip_force`: the Maxwell-slip elements' stiffnesses [N/m] and slip
///   forces (N), `elements` (1 to 32) of each
/// * `gain`: correction gain [1/s]
///
/// Returns 0, or the status code of the first invalid parameter.
///
/// # Safety
/// `out`, `gains` and `lp` must be null or point to valid, aligned structs; `stiffness` and
/// `slip_force` null or valid for `elements` doubles.
#[no_mangle]
pub unsafe extern "C" fn niasa_friction_observer_f64_init(
    out: *mut niasa_friction_observer_f64_params,
    gains: *const NiasaPidGains,
    lp: *const NiasaLoop,
    stiffness: *const f64,
    slip_force: *const f64,
    elements: u32,
    gain: f64,
) -> i32 {
    let Some((k, f)) = elements_of(stiffness, slip_force, elements) else {
        return crate::NULL_POINTER;
    };
    init(out, gains, lp, |g, l| {
        FrictionObserverParams::new(g, l, k, f, gain)
    })
}

/// A fresh state: reference `reference_m` (m), reading `counts` (counts), integral
/// `integral` (N), model friction `friction_model` (N). Returns 0 or a status code.
///
/// # Safety
/// `params` and `state` must be null or point to valid, aligned structs.
#[no_mangle]
pub unsafe extern "C" fn niasa_friction_observer_f64_reset(
    params: *const niasa_friction_observer_f64_params,
    state: *mut niasa_friction_observer_f64_state,
    reference_m: f64,
    counts: i64,
    integral: f64,
    friction_model: f64,
) -> i32 {
    let reference = Reference::Meters(reference_m);
    reset(params, state, reference, counts, integral, friction_model)
}

/// A fresh state with the reference `reference_counts` (counts) (otherwise as
/// `niasa_friction_observer_f64_reset`).
///
/// # Safety
/// `params` and `state` must be null or point to valid, aligned structs.
#[no_mangle]
pub unsafe extern "C" fn niasa_friction_observer_f64_reset_counts(
    params: *const niasa_friction_observer_f64_params,
    state: *mut niasa_friction_observer_f64_state,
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
pub unsafe extern "C" fn niasa_friction_observer_f64_update(
    params: *const niasa_friction_observer_f64_params,
    state: *mut niasa_friction_observer_f64_state,
    reference_m: f64,
    counts: i64,
    vff: f64,
    aff: f64,
) -> f64 {
    let reference = Reference::Meters(reference_m);
    step(params, state, reference, counts, vff, aff)
}

/// One sample with the reference `reference_counts` (counts): the error formed in integer
/// counts (otherwise as `niasa_friction_observer_f64_update`).
///
/// # Safety
/// `params` and `state` must be null or point to valid, aligned structs.
#[no_mangle]
pub unsafe extern "C" fn niasa_friction_observer_f64_update_counts(
    params: *const niasa_friction_observer_f64_params,
    state: *mut niasa_friction_observer_f64_state,
    reference_counts: i64,
    counts: i64,
    vff: f64,
    aff: f64,
) -> f64 {
    let reference = Reference::Counts(reference_counts);
    step(params, state, reference, counts, vff, aff)
}

/// Per-sample coefficients of the friction observer, f32 (fill with `niasa_friction_observer_f32_init` or an exported
/// initialiser).
pub type niasa_friction_observer_f32_params = FrictionObserverParams<f32>;
/// Running state of the friction observer, f32 (caller-allocated; set with `niasa_friction_observer_f32_reset`).
pub type niasa_friction_observer_f32_state = FrictionObserverState<f32>;

/// The coefficients from SI gains `gains` and loop `lp`, and:
/// * `stiffness`, `slip_force`: the Maxwell-slip elements' stiffnesses [N/m] and slip
///   forces (N), `elements` (1 to 32) of each
/// * `gain`: correction gain [1/s]
///
/// Returns 0, or the status code of the first invalid parameter.
///
/// # Safety
/// `out`, `gains` and `lp` must be null or point to valid, aligned structs; `stiffness` and
/// `slip_force` null or valid for `elements` doubles.
#[no_mangle]
pub unsafe extern "C" fn niasa_friction_observer_f32_init(
    out: *mut niasa_friction_observer_f32_params,
    gains: *const NiasaPidGains,
    lp: *const NiasaLoop,
    stiffness: *const f64,
    slip_force: *const f64,
    elements: u32,
    gain: f64,
) -> i32 {
    let Some((k, f)) = elements_of(stiffness, slip_force, elements) else {
        return crate::NULL_POINTER;
    };
    init(out, gains, lp, |g, l| {
        FrictionObserverParams::new(g, l, k, f, gain)
    })
}

/// A fresh state: reference `reference_m` (m), reading `counts` (counts), integral
/// `integral` (N), model friction `friction_model` (N). Returns 0 or a status code.
///
/// # Safety
/// `params` and `state` must be null or point to valid, aligned structs.
#[no_mangle]
pub unsafe extern "C" fn niasa_friction_observer_f32_reset(
    params: *const niasa_friction_observer_f32_params,
    state: *mut niasa_friction_observer_f32_state,
    reference_m: f32,
    counts: i64,
    integral: f32,
    friction_model: f32,
) -> i32 {
    let reference = Reference::Meters(reference_m);
    reset(params, state, reference, counts, integral, friction_model)
}

/// A fresh state with the reference `reference_counts` (counts) (otherwise as
/// `niasa_friction_observer_f32_reset`).
///
/// # Safety
/// `params` and `state` must be null or point to valid, aligned structs.
#[no_mangle]
pub unsafe extern "C" fn niasa_friction_observer_f32_reset_counts(
    params: *const niasa_friction_observer_f32_params,
    state: *mut niasa_friction_observer_f32_state,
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
pub unsafe extern "C" fn niasa_friction_observer_f32_update(
    params: *const niasa_friction_observer_f32_params,
    state: *mut niasa_friction_observer_f32_state,
    reference_m: f32,
    counts: i64,
    vff: f32,
    aff: f32,
) -> f32 {
    let reference = Reference::Meters(reference_m);
    step(params, state, reference, counts, vff, aff)
}

/// One sample with the reference `reference_counts` (counts): the error formed in integer
/// counts (otherwise as `niasa_friction_observer_f32_update`).
///
/// # Safety
/// `params` and `state` must be null or point to valid, aligned structs.
#[no_mangle]
pub unsafe extern "C" fn niasa_friction_observer_f32_update_counts(
    params: *const niasa_friction_observer_f32_params,
    state: *mut niasa_friction_observer_f32_state,
    reference_counts: i64,
    counts: i64,
    vff: f32,
    aff: f32,
) -> f32 {
    let reference = Reference::Counts(reference_counts);
    step(params, state, reference, counts, vff, aff)
}
