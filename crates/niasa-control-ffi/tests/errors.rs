//! The C ABI's refusals: status codes that name the parameter, null pointers, bad starts.

use std::ffi::CStr;
use std::ptr::{null, null_mut};

use niasa_control_ffi::*;

const GAINS: NiasaPidGains = NiasaPidGains {
    kp: 3.2e5,
    ki: 1.1e7,
    kd: 540.0,
    derivative_cutoff: 2100.0,
    kvff: 0.0,
    kaff: 0.0,
};

const LOOP: NiasaLoop = NiasaLoop {
    period: 1.0 / 8000.0,
    force_limit: 12.0,
    resolution: 4e-6 / 65536.0,
};

fn name(code: i32) -> String {
    // SAFETY: the function returns a static NUL-terminated string for any code.
    unsafe { CStr::from_ptr(niasa_control_parameter_name(code)) }
        .to_string_lossy()
        .into_owned()
}

/// Fails if an invalid parameter is accepted, or its status code names another parameter (a
/// name missing from the C ABI's table, such as a new law's, reads "unknown").
#[test]
fn invalid_parameters_are_named() {
    let mut p = niasa_niasa_f64_params::default();
    let bad_kp = NiasaPidGains { kp: -1.0, ..GAINS };
    let bad_period = NiasaLoop {
        period: 0.0,
        ..LOOP
    };
    // SAFETY: valid pointers to live values.
    unsafe {
        let ok = niasa_niasa_f64_init(&mut p, &GAINS, &LOOP, 0.01, 4e6, 0.6, 1.0);
        assert_eq!(ok, 0);
        let cases = [
            (
                niasa_niasa_f64_init(&mut p, &bad_kp, &LOOP, 0.01, 4e6, 0.6, 1.0),
                "kp",
            ),
            (
                niasa_niasa_f64_init(&mut p, &GAINS, &bad_period, 0.01, 4e6, 0.6, 1.0),
                "period",
            ),
            (
                niasa_niasa_f64_init(&mut p, &GAINS, &LOOP, 0.0, 4e6, 0.6, 1.0),
                "tau_d",
            ),
            (
                niasa_niasa_f64_init(&mut p, &GAINS, &LOOP, 0.01, 4e6, -0.6, 1.0),
                "fc_hat",
            ),
            (
                niasa_reset_pid_f32_init(null_mut(), &GAINS, &LOOP, 1e-8, 0, 0.0, 1.0),
                "null pointer",
            ),
            (
                niasa_reset_pid_f64_init(&mut Default::default(), &GAINS, &LOOP, 1e-8, 7, 0.0, 1.0),
                "mode",
            ),
            (
                niasa_impulsive_f64_init(
                    &mut Default::default(),
                    &GAINS,
                    &LOOP,
                    1e-8,
                    1e-5,
                    1e6,
                    0.0,
                ),
                "pulse_width",
            ),
            (
                niasa_impulsive_f32_init(
                    &mut Default::default(),
                    &GAINS,
                    &LOOP,
                    1e-8,
                    2.5e-4,
                    1e6,
                    -1.0,
                ),
                "rest",
            ),
            (
                niasa_friction_feedforward_f64_init_dahl(
                    &mut Default::default(),
                    &GAINS,
                    &LOOP,
                    2,
                    4e6,
                    0.6,
                    1.0,
                ),
                "drive",
            ),
            (
                niasa_friction_feedforward_f32_init_dahl(
                    &mut Default::default(),
                    &GAINS,
                    &LOOP,
                    1,
                    -4e6,
                    0.6,
                    1.0,
                ),
                "sigma",
            ),
            (
                niasa_friction_feedforward_f32_init_dahl(
                    &mut Default::default(),
                    &GAINS,
                    &LOOP,
                    1,
                    4e6,
                    0.0,
                    1.0,
                ),
                "fc",
            ),
            (
                niasa_friction_feedforward_f64_init_maxwell_slip(
                    &mut Default::default(),
                    &GAINS,
                    &LOOP,
                    0,
                    null(),
                    null(),
                    2,
                ),
                "null pointer",
            ),
            (
                niasa_friction_feedforward_f64_init_maxwell_slip(
                    &mut Default::default(),
                    &GAINS,
                    &LOOP,
                    0,
                    [1e6, -1e6].as_ptr(),
                    [0.1, 0.1].as_ptr(),
                    2,
                ),
                "stiffness",
            ),
            (
                niasa_friction_feedforward_f32_init_maxwell_slip(
                    &mut Default::default(),
                    &GAINS,
                    &LOOP,
                    3,
                    [1e6].as_ptr(),
                    [0.1].as_ptr(),
                    1,
                ),
                "drive",
            ),
        ];
        let lugre = |f: fn(&mut [f64; 6]), drive: u32| {
            let mut m = [8.66e6, 4e3, 0.5, 0.6, 0.8, 1e-3];
            f(&mut m);
            let [s0, s1, s2, fc, fs, vs] = m;
            let out = &mut Default::default();
            niasa_friction_feedforward_f64_init_lugre(
                out, &GAINS, &LOOP, drive, s0, s1, s2, fc, fs, vs,
            )
        };
        assert_eq!(lugre(|_| (), 0), 0);
        let f32_ok = niasa_friction_feedforward_f32_init_lugre(
            &mut Default::default(),
            &GAINS,
            &LOOP,
            1,
            8.66e6,
            4e3,
            0.5,
            0.6,
            0.8,
            1e-3,
        );
        assert_eq!(f32_ok, 0);
        let lugre_cases = [
            (lugre(|m| m[0] = 0.0, 0), "sigma0"),
            (lugre(|m| m[1] = -1.0, 0), "sigma1"),
            (lugre(|m| m[2] = f64::NAN, 0), "sigma2"),
            (lugre(|m| m[3] = 0.0, 0), "fc"),
            (lugre(|m| m[4] = 0.5, 0), "fs"),
            (lugre(|m| m[5] = 0.0, 0), "vs"),
            (lugre(|_| (), 2), "drive"),
        ];
        let gms = |f: fn(&mut [f64; 5]), k: *const f64| {
            let mut m = [3e3, 0.5, 1e-3, 1.3, 600.0];
            f(&mut m);
            let [s1, s2, vs, ratio, c] = m;
            let (out, slip) = (&mut Default::default(), [0.2, 0.1].as_ptr());
            niasa_friction_feedforward_f32_init_gms(
                out, &GAINS, &LOOP, 0, k, slip, 2, s1, s2, vs, ratio, c,
            )
        };
        let k = [1e6, 5e5].as_ptr();
        assert_eq!(gms(|_| (), k), 0);
        let gms_cases = [
            (gms(|m| m[0] = -1.0, k), "sigma1"),
            (gms(|m| m[2] = 0.0, k), "vs"),
            (gms(|m| m[3] = 0.9, k), "fs_ratio"),
            (gms(|m| m[4] = 0.0, k), "attraction"),
            (gms(|_| (), null()), "null pointer"),
            (gms(|_| (), [1e6, -5e5].as_ptr()), "stiffness"),
        ];
        let ep = |z_ba: f64, fs: f64| {
            let out = &mut Default::default();
            niasa_friction_feedforward_f64_init_elastoplastic(
                out, &GAINS, &LOOP, 1, 8.66e6, 4e3, 0.0, 0.6, fs, 1e-3, z_ba,
            )
        };
        assert_eq!(ep(3e-8, 0.8), 0);
        let ep_cases = [
            (ep(7e-8, 0.8), "z_ba"),
            (ep(-1e-9, 0.8), "z_ba"),
            (ep(3e-8, 0.5), "fs"),
        ];
        let cases = cases
            .into_iter()
            .chain(lugre_cases)
            .chain(gms_cases)
            .chain(ep_cases);
        for (code, expected) in cases {
            assert_ne!(code, 0, "{expected} accepted");
            assert_eq!(name(code), expected);
        }
    }
}

/// Fails if a start outside the model's bound is accepted or a null pointer is dereferenced.
#[test]
fn bad_starts_and_null_pointers_are_refused() {
    let mut p = niasa_niasa_f32_params::default();
    let mut s = niasa_niasa_f32_state::default();
    // SAFETY: valid pointers to live values, or null.
    unsafe {
        assert_eq!(
            niasa_niasa_f32_init(&mut p, &GAINS, &LOOP, 0.01, 4e6, 0.6, 1.0),
            0
        );
        let rc = niasa_niasa_f32_reset_counts(&p, &mut s, 0, 0, 0.0, 0.7);
        assert_eq!(name(rc), "start.friction_model");
        let rc = niasa_niasa_f32_reset_counts(&p, &mut s, 0, 0, f32::NAN, 0.0);
        assert_eq!(name(rc), "start.integrator");
        assert_eq!(niasa_niasa_f32_reset_counts(&p, &mut s, 0, 0, 0.0, 0.0), 0);
        assert!(niasa_niasa_f32_update_counts(null(), &mut s, 5, 0, 0.0, 0.0).is_nan());
        assert!(niasa_niasa_f32_update_counts(&p, null_mut(), 5, 0, 0.0, 0.0).is_nan());
        let u = niasa_niasa_f32_update_counts(&p, &mut s, 5, 0, 0.0, 0.0);
        assert!(u > 0.0, "5 counts of positive error push forward: {u}");
        // LuGre's bound is its stiction level fs (0.8 N), not fc (0.6 N).
        let mut q = niasa_friction_feedforward_f64_params::default();
        let mut t = niasa_friction_feedforward_f64_state::default();
        let rc = niasa_friction_feedforward_f64_init_lugre(
            &mut q, &GAINS, &LOOP, 0, 8.66e6, 4e3, 0.0, 0.6, 0.8, 1e-3,
        );
        assert_eq!(rc, 0);
        assert_eq!(
            niasa_friction_feedforward_f64_reset(&q, &mut t, 0.0, 0, 0.0, 0.7),
            0
        );
        let rc = niasa_friction_feedforward_f64_reset(&q, &mut t, 0.0, 0, 0.0, 0.9);
        assert_eq!(name(rc), "start.friction_model");
    }
}
