//! The C ABI of friction feedforward: f64 and f32.

use niasa_control::{
    ElastoplasticModel, FeedforwardDrive, FrictionFeedforwardParams, FrictionFeedforwardState,
    GmsModel, InvalidParameter, LuGreModel, Real, Reference,
};

use crate::friction_observer::elements_of;
use crate::{init, reset, step, NiasaLoop, NiasaPidGains};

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

/// A Dahl model's coefficients through `out` (status as [`init`]).
///
/// # Safety
/// As the `_init_dahl` functions.
unsafe fn init_dahl<T: Real>(
    out: *mut FrictionFeedforwardParams<T>,
    gains: *const NiasaPidGains,
    lp: *const NiasaLoop,
    drive: u32,
    (sigma, fc, shape): (f64, f64, f64),
) -> i32 {
    init(out, gains, lp, |g, l| {
        FrictionFeedforwardParams::dahl(g, l, drive_of(drive)?, sigma, fc, shape)
    })
}

/// A Maxwell-slip model's coefficients through `out` (status as [`init`]; -1 for a null
/// element pointer).
///
/// # Safety
/// As the `_init_maxwell_slip` functions.
unsafe fn init_maxwell_slip<T: Real>(
    out: *mut FrictionFeedforwardParams<T>,
    gains: *const NiasaPidGains,
    lp: *const NiasaLoop,
    drive: u32,
    (stiffness, slip_force, elements): (*const f64, *const f64, u32),
) -> i32 {
    let Some((k, f)) = elements_of(stiffness, slip_force, elements) else {
        return crate::NULL_POINTER;
    };
    init(out, gains, lp, |g, l| {
        FrictionFeedforwardParams::maxwell_slip(g, l, drive_of(drive)?, k, f)
    })
}

/// A LuGre model's coefficients through `out` (status as [`init`]).
///
/// # Safety
/// As the `_init_lugre` functions.
unsafe fn init_lugre<T: Real>(
    out: *mut FrictionFeedforwardParams<T>,
    gains: *const NiasaPidGains,
    lp: *const NiasaLoop,
    drive: u32,
    model: LuGreModel,
) -> i32 {
    init(out, gains, lp, |g, l| {
        FrictionFeedforwardParams::lugre(g, l, drive_of(drive)?, &model)
    })
}

/// A GMS model's coefficients through `out` (status as [`init`]; -1 for a null element
/// pointer).
///
/// # Safety
/// As the `_init_gms` functions.
unsafe fn init_gms<T: Real>(
    out: *mut FrictionFeedforwardParams<T>,
    gains: *const NiasaPidGains,
    lp: *const NiasaLoop,
    drive: u32,
    (stiffness, slip_force, elements): (*const f64, *const f64, u32),
    model: GmsModel,
) -> i32 {
    let Some(elements) = elements_of(stiffness, slip_force, elements) else {
        return crate::NULL_POINTER;
    };
    init(out, gains, lp, |g, l| {
        FrictionFeedforwardParams::gms(g, l, drive_of(drive)?, elements, &model)
    })
}

/// An elastoplastic model's coefficients through `out` (status as [`init`]).
///
/// # Safety
/// As the `_init_elastoplastic` functions.
unsafe fn init_elastoplastic<T: Real>(
    out: *mut FrictionFeedforwardParams<T>,
    gains: *const NiasaPidGains,
    lp: *const NiasaLoop,
    drive: u32,
    model: ElastoplasticModel,
) -> i32 {
    init(out, gains, lp, |g, l| {
        FrictionFeedforwardParams::elastoplastic(g, l, drive_of(drive)?, &model)
    })
}

/// Per-sample coefficients of friction feedforward, f64 (fill with a `niasa_friction_feedforward_f64_init_<model>` or an exported
/// initialiser).
pub type niasa_friction_feedforward_f64_params = FrictionFeedforwardParams<f64>;
/// Running state of friction feedforward, f64 (caller-allocated; set with `niasa_friction_feedforward_f64_reset`).
pub type niasa_friction_feedforward_f64_state = FrictionFeedforwardState<f64>;

/// The coefficients of a Dahl model from SI gains `gains` and loop `lp`: stiffness `sigma`
/// [N/m] (0: no model), Coulomb level `fc` (N) and shape `shape` [-], advanced by `drive` (0
/// the measured increments, 1 the reference increments). Returns 0, or the status code of the
/// first invalid parameter.
///
/// # Safety
/// `out`, `gains` and `lp` must be null or point to valid, aligned structs.
#[no_mangle]
pub unsafe extern "C" fn niasa_friction_feedforward_f64_init_dahl(
    out: *mut niasa_friction_feedforward_f64_params,
    gains: *const NiasaPidGains,
    lp: *const NiasaLoop,
    drive: u32,
    sigma: f64,
    fc: f64,
    shape: f64,
) -> i32 {
    init_dahl(out, gains, lp, drive, (sigma, fc, shape))
}

/// The coefficients of a Maxwell-slip model from SI gains `gains` and loop `lp`: `elements` (1
/// to 32) element stiffnesses `stiffness` [N/m] and slip forces `slip_force` (N), advanced by
/// `drive` (as `niasa_friction_feedforward_f64_init_dahl`). Returns 0, -1 for a null pointer,
/// or the status code of the first invalid parameter.
///
/// # Safety
/// `out`, `gains` and `lp` must be null or point to valid, aligned structs; `stiffness` and
/// `slip_force` null or valid for `elements` doubles.
#[no_mangle]
pub unsafe extern "C" fn niasa_friction_feedforward_f64_init_maxwell_slip(
    out: *mut niasa_friction_feedforward_f64_params,
    gains: *const NiasaPidGains,
    lp: *const NiasaLoop,
    drive: u32,
    stiffness: *const f64,
    slip_force: *const f64,
    elements: u32,
) -> i32 {
    init_maxwell_slip(out, gains, lp, drive, (stiffness, slip_force, elements))
}

/// The coefficients of a LuGre model from SI gains `gains` and loop `lp` (its period is the
/// model's sample): bristle stiffness `sigma0` [N/m], micro-damping `sigma1` [N·s/m], viscous
/// friction `sigma2` [N·s/m], Coulomb and stiction levels `fc`, `fs` (N) (`fs >= fc`) and
/// Stribeck velocity `vs` [m/s], advanced by `drive` (as
/// `niasa_friction_feedforward_f64_init_dahl`). Returns 0, or the status code of the first
/// invalid parameter.
///
/// # Safety
/// `out`, `gains` and `lp` must be null or point to valid, aligned structs.
#[no_mangle]
#[allow(clippy::too_many_arguments)]
pub unsafe extern "C" fn niasa_friction_feedforward_f64_init_lugre(
    out: *mut niasa_friction_feedforward_f64_params,
    gains: *const NiasaPidGains,
    lp: *const NiasaLoop,
    drive: u32,
    sigma0: f64,
    sigma1: f64,
    sigma2: f64,
    fc: f64,
    fs: f64,
    vs: f64,
) -> i32 {
    let model = LuGreModel {
        sigma0,
        sigma1,
        sigma2,
        fc,
        fs,
        vs,
    };
    init_lugre(out, gains, lp, drive, model)
}

/// The coefficients of a generalized Maxwell-slip (GMS) model from SI gains `gains` and loop
/// `lp` (its period is the model's sample): `elements` (1 to 32) element stiffnesses
/// `stiffness` [N/m] and Coulomb slip forces `slip_force` (N), micro-damping `sigma1` and
/// viscous friction `sigma2` [N·s/m], Stribeck velocity `vs` [m/s], stiction ratio `fs_ratio`
/// [-] (>= 1) and attraction `attraction` [N/s], advanced by `drive` (as
/// `niasa_friction_feedforward_f64_init_dahl`). Returns 0, -1 for a null pointer, or the status
/// code of the first invalid parameter.
///
/// # Safety
/// `out`, `gains` and `lp` must be null or point to valid, aligned structs; `stiffness` and
/// `slip_force` null or valid for `elements` doubles.
#[no_mangle]
#[allow(clippy::too_many_arguments)]
pub unsafe extern "C" fn niasa_friction_feedforward_f64_init_gms(
    out: *mut niasa_friction_feedforward_f64_params,
    gains: *const NiasaPidGains,
    lp: *const NiasaLoop,
    drive: u32,
    stiffness: *const f64,
    slip_force: *const f64,
    elements: u32,
    sigma1: f64,
    sigma2: f64,
    vs: f64,
    fs_ratio: f64,
    attraction: f64,
) -> i32 {
    let model = GmsModel {
        sigma1,
        sigma2,
        vs,
        fs_ratio,
        attraction,
    };
    init_gms(
        out,
        gains,
        lp,
        drive,
        (stiffness, slip_force, elements),
        model,
    )
}

/// The coefficients of an elastoplastic model from SI gains `gains` and loop `lp` (its period
/// is the model's sample): LuGre's `sigma0` [N/m], `sigma1`, `sigma2` [N·s/m], `fc`, `fs` (N)
/// and `vs` [m/s] (as `niasa_friction_feedforward_f64_init_lugre`) and the breakaway
/// deflection `z_ba` (m) (`0 <= z_ba < fc / sigma0`), advanced by `drive` (as
/// `niasa_friction_feedforward_f64_init_dahl`). Returns 0, or the status code of the first
/// invalid parameter.
///
/// # Safety
/// `out`, `gains` and `lp` must be null or point to valid, aligned structs.
#[no_mangle]
#[allow(clippy::too_many_arguments)]
pub unsafe extern "C" fn niasa_friction_feedforward_f64_init_elastoplastic(
    out: *mut niasa_friction_feedforward_f64_params,
    gains: *const NiasaPidGains,
    lp: *const NiasaLoop,
    drive: u32,
    sigma0: f64,
    sigma1: f64,
    sigma2: f64,
    fc: f64,
    fs: f64,
    vs: f64,
    z_ba: f64,
) -> i32 {
    let lugre = LuGreModel {
        sigma0,
        sigma1,
        sigma2,
        fc,
        fs,
        vs,
    };
    init_elastoplastic(out, gains, lp, drive, ElastoplasticModel { lugre, z_ba })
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

/// Per-sample coefficients of friction feedforward, f32 (fill with a `niasa_friction_feedforward_f32_init_<model>` or an exported
/// initialiser).
pub type niasa_friction_feedforward_f32_params = FrictionFeedforwardParams<f32>;
/// Running state of friction feedforward, f32 (caller-allocated; set with `niasa_friction_feedforward_f32_reset`).
pub type niasa_friction_feedforward_f32_state = FrictionFeedforwardState<f32>;

/// The coefficients of a Dahl model from SI gains `gains` and loop `lp`: stiffness `sigma`
/// [N/m] (0: no model), Coulomb level `fc` (N) and shape `shape` [-], advanced by `drive` (0
/// the measured increments, 1 the reference increments). Returns 0, or the status code of the
/// first invalid parameter.
///
/// # Safety
/// `out`, `gains` and `lp` must be null or point to valid, aligned structs.
#[no_mangle]
pub unsafe extern "C" fn niasa_friction_feedforward_f32_init_dahl(
    out: *mut niasa_friction_feedforward_f32_params,
    gains: *const NiasaPidGains,
    lp: *const NiasaLoop,
    drive: u32,
    sigma: f64,
    fc: f64,
    shape: f64,
) -> i32 {
    init_dahl(out, gains, lp, drive, (sigma, fc, shape))
}

/// The coefficients of a Maxwell-slip model from SI gains `gains` and loop `lp`: `elements` (1
/// to 32) element stiffnesses `stiffness` [N/m] and slip forces `slip_force` (N), advanced by
/// `drive` (as `niasa_friction_feedforward_f32_init_dahl`). Returns 0, -1 for a null pointer,
/// or the status code of the first invalid parameter.
///
/// # Safety
/// `out`, `gains` and `lp` must be null or point to valid, aligned structs; `stiffness` and
/// `slip_force` null or valid for `elements` doubles.
#[no_mangle]
pub unsafe extern "C" fn niasa_friction_feedforward_f32_init_maxwell_slip(
    out: *mut niasa_friction_feedforward_f32_params,
    gains: *const NiasaPidGains,
    lp: *const NiasaLoop,
    drive: u32,
    stiffness: *const f64,
    slip_force: *const f64,
    elements: u32,
) -> i32 {
    init_maxwell_slip(out, gains, lp, drive, (stiffness, slip_force, elements))
}

/// The coefficients of a LuGre model from SI gains `gains` and loop `lp` (its period is the
/// model's sample): bristle stiffness `sigma0` [N/m], micro-damping `sigma1` [N·s/m], viscous
/// friction `sigma2` [N·s/m], Coulomb and stiction levels `fc`, `fs` (N) (`fs >= fc`) and
/// Stribeck velocity `vs` [m/s], advanced by `drive` (as
/// `niasa_friction_feedforward_f32_init_dahl`). Returns 0, or the status code of the first
/// invalid parameter.
///
/// # Safety
/// `out`, `gains` and `lp` must be null or point to valid, aligned structs.
#[no_mangle]
#[allow(clippy::too_many_arguments)]
pub unsafe extern "C" fn niasa_friction_feedforward_f32_init_lugre(
    out: *mut niasa_friction_feedforward_f32_params,
    gains: *const NiasaPidGains,
    lp: *const NiasaLoop,
    drive: u32,
    sigma0: f64,
    sigma1: f64,
    sigma2: f64,
    fc: f64,
    fs: f64,
    vs: f64,
) -> i32 {
    let model = LuGreModel {
        sigma0,
        sigma1,
        sigma2,
        fc,
        fs,
        vs,
    };
    init_lugre(out, gains, lp, drive, model)
}

/// The coefficients of a generalized Maxwell-slip (GMS) model from SI gains `gains` and loop
/// `lp` (its period is the model's sample): `elements` (1 to 32) element stiffnesses
/// `stiffness` [N/m] and Coulomb slip forces `slip_force` (N), micro-damping `sigma1` and
/// viscous friction `sigma2` [N·s/m], Stribeck velocity `vs` [m/s], stiction ratio `fs_ratio`
/// [-] (>= 1) and attraction `attraction` [N/s], advanced by `drive` (as
/// `niasa_friction_feedforward_f32_init_dahl`). Returns 0, -1 for a null pointer, or the status
/// code of the first invalid parameter.
///
/// # Safety
/// `out`, `gains` and `lp` must be null or point to valid, aligned structs; `stiffness` and
/// `slip_force` null or valid for `elements` doubles.
#[no_mangle]
#[allow(clippy::too_many_arguments)]
pub unsafe extern "C" fn niasa_friction_feedforward_f32_init_gms(
    out: *mut niasa_friction_feedforward_f32_params,
    gains: *const NiasaPidGains,
    lp: *const NiasaLoop,
    drive: u32,
    stiffness: *const f64,
    slip_force: *const f64,
    elements: u32,
    sigma1: f64,
    sigma2: f64,
    vs: f64,
    fs_ratio: f64,
    attraction: f64,
) -> i32 {
    let model = GmsModel {
        sigma1,
        sigma2,
        vs,
        fs_ratio,
        attraction,
    };
    init_gms(
        out,
        gains,
        lp,
        drive,
        (stiffness, slip_force, elements),
        model,
    )
}

/// The coefficients of an elastoplastic model from SI gains `gains` and loop `lp` (its period
/// is the model's sample): LuGre's `sigma0` [N/m], `sigma1`, `sigma2` [N·s/m], `fc`, `fs` (N)
/// and `vs` [m/s] (as `niasa_friction_feedforward_f32_init_lugre`) and the breakaway
/// deflection `z_ba` (m) (`0 <= z_ba < fc / sigma0`), advanced by `drive` (as
/// `niasa_friction_feedforward_f32_init_dahl`). Returns 0, or the status code of the first
/// invalid parameter.
///
/// # Safety
/// `out`, `gains` and `lp` must be null or point to valid, aligned structs.
#[no_mangle]
#[allow(clippy::too_many_arguments)]
pub unsafe extern "C" fn niasa_friction_feedforward_f32_init_elastoplastic(
    out: *mut niasa_friction_feedforward_f32_params,
    gains: *const NiasaPidGains,
    lp: *const NiasaLoop,
    drive: u32,
    sigma0: f64,
    sigma1: f64,
    sigma2: f64,
    fc: f64,
    fs: f64,
    vs: f64,
    z_ba: f64,
) -> i32 {
    let lugre = LuGreModel {
        sigma0,
        sigma1,
        sigma2,
        fc,
        fs,
        vs,
    };
    init_elastoplastic(out, gains, lp, drive, ElastoplasticModel { lugre, z_ba })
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
