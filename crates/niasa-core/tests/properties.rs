//! Property tests: random valid stages (every friction model of the family), controllers and
//! references never panic, never produce a non-finite state over 1 s, and the true friction of
//! a rate-independent model (Dahl, Maxwell-slip) never exceeds its force bound; LuGre's bristle
//! force never exceeds fs. Each strategy is also sampled deterministically
//! (`*_reach_every_arm`) to show that every arm of its test runs: results and divergences,
//! runnable sizes and refused ones.

use niasa_core::control::Precision;
use niasa_core::control::{
    DisturbanceObserver, Dither, Drive, FrictionFeedforward, FrictionObserver, Higs,
    ImpulsiveControl, Npid, ResetMode, ResetPid, VariableGainIntegral,
};
use niasa_core::friction::{FrictionModel, FrictionState};
use niasa_core::metrics::MetricSettings;
use niasa_core::{
    run_chain, run_chains, simulate, Chain, ChainSettings, ChainStep, Controller, Dahl, Friction,
    LuGre, MaxwellSlip, NiasaError, Pid, PointToPoint, Reference, Stage, Start, StepMove,
};
use proptest::prelude::*;
use proptest::strategy::ValueTree;
use proptest::test_runner::TestRunner;

/// `n` values of `strategy` from proptest's fixed-seed runner (the same draws every run).
fn draws<S: Strategy>(strategy: S, n: usize) -> Vec<S::Value> {
    let mut runner = TestRunner::deterministic();
    (0..n)
        .map(|_| strategy.new_tree(&mut runner).unwrap().current())
        .collect()
}

/// A friction model of any family member, with stiffness about `sigma` and level about `fc`.
fn friction_strategy(sigma: f64, fc: f64, shape: f64) -> impl Strategy<Value = Friction> {
    prop_oneof![
        Just(Friction::Dahl(Dahl { sigma, fc, shape })),
        (0.0f64..4000.0, 0.0f64..20.0, 1.0f64..1.5, 1e-4f64..1e-2).prop_map(
            move |(s1, s2, ratio, vs)| Friction::LuGre(
                LuGre::new(sigma, s1, s2, fc, fc * ratio, vs).unwrap()
            )
        ),
        (1usize..12).prop_map(move |n| Friction::MaxwellSlip(
            MaxwellSlip::matching(
                &Dahl {
                    sigma,
                    fc,
                    shape: 1.0
                },
                n
            )
            .unwrap()
        )),
    ]
}

fn stage_strategy() -> impl Strategy<Value = Stage> {
    (
        0.2f64..20.0,  // mass
        1e5f64..3e7,   // sigma
        0.05f64..3.0,  // fc
        0.3f64..3.0,   // shape
        1usize..10,    // substeps
        0usize..4,     // delay
        0.0f64..2e-9,  // sensor noise
        0.0f64..1e-2,  // force noise
        -0.2f64..0.2,  // bias
        0.0f64..50.0,  // viscous
        -4.3f64..-1.0, // log10 travel: 50 µm (divergence beyond 0.5 mm) to 0.1 m
    )
        .prop_flat_map(
            |(mass, sigma, fc, shape, substeps, delay, sn, fnz, bias, visc, travel)| {
                friction_strategy(sigma, fc, shape).prop_map(move |friction| Stage {
                    mass,
                    friction: Some(friction),
                    substeps,
                    delay_samples: delay,
                    sensor_noise: sn,
                    force_noise: fnz,
                    bias_force: bias,
                    viscous: visc,
                    travel: 10f64.powf(travel),
                    ..Stage::als130h()
                })
            },
        )
}

fn controller_strategy() -> impl Strategy<Value = Controller> {
    (
        0.0f64..2e6,
        0.0f64..2e8,
        0.0f64..5e3,
        prop::option::of(50.0f64..3500.0),
        0usize..13,
        (1e-3f64..0.1, 0.0f64..2e7, 0.05f64..2.0),
        (0.0f64..1e-6, 0.0f64..20.0, 0.1f64..500.0, 0.0f64..1.0),
    )
        .prop_map(
            |(kp, ki, kd, cutoff, kind, (tau, sh, fh), (band, gain, f, amp))| {
                let pid = Pid {
                    kp,
                    ki,
                    kd,
                    derivative_cutoff: cutoff,
                    kvff: 0.0,
                    kaff: 0.0,
                    ksff: 0.0,
                    feedforward_timing: Default::default(),
                };
                let dahl = Dahl {
                    sigma: sh,
                    fc: fh,
                    shape: 1.0,
                };
                match kind {
                    0 => Controller::pid(pid),
                    1 => Controller::niasa(pid, tau, sh, fh, 1.0).unwrap(),
                    2 => Controller::FrictionFeedforward(FrictionFeedforward {
                        pid,
                        model: Friction::Dahl(dahl),
                        drive: if band > 5e-7 {
                            Drive::Measured
                        } else {
                            Drive::Reference
                        },
                    }),
                    3 => Controller::DisturbanceObserver(DisturbanceObserver::strict(
                        pid,
                        0.5 + gain,
                        f,
                    )),
                    4 => Controller::ResetPid(ResetPid::every(pid, band)),
                    5 => Controller::VariableGainIntegral(VariableGainIntegral { pid, band, gain }),
                    6 => Controller::DisturbanceObserver(DisturbanceObserver {
                        integral: amp,
                        q_order: 1 + (gain as usize) % 4,
                        proper: true,
                        ..DisturbanceObserver::strict(pid, 0.5 + gain, f)
                    }),
                    7 => Controller::ResetPid(ResetPid {
                        mode: ResetMode::OncePerMove,
                        fraction: amp,
                        ..ResetPid::every(pid, band)
                    }),
                    8 => Controller::Npid(Npid { pid, band, gain }),
                    9 => Controller::Higs(Higs {
                        pid,
                        omega_h: f,
                        k_h: kp * amp,
                        band,
                    }),
                    10 => Controller::FrictionObserver(FrictionObserver {
                        pid,
                        model: MaxwellSlip::matching(&Dahl::new(sh.max(1.0), fh, 1.0).unwrap(), 4)
                            .unwrap(),
                        gain: f,
                    }),
                    11 => Controller::ImpulsiveControl(ImpulsiveControl {
                        pid,
                        band,
                        pulse_width: 1e-4 * (1.0 + gain),
                        stiffness: sh * amp,
                        rest: 1e-3 * amp,
                    }),
                    // Below the default stage's Nyquist frequency (4 kHz): a dither at or above
                    // it is refused, by design.
                    _ => Controller::Dither(Dither {
                        pid,
                        amplitude: amp,
                        // Up to 3.95 kHz: below the stage's 4 kHz Nyquist frequency (above it
                        // the law is refused by name, `below_nyquist`).
                        frequency_hz: 7.9 * f,
                        off_band: band,
                        off_hold: 0.01,
                        fade: 0.0,
                    }),
                }
            },
        )
}

/// A stage, a controller, a move of `frac` half-travels at `accel` \[m/s²\], a noise seed.
fn simulation_strategy() -> impl Strategy<Value = (Stage, Controller, f64, f64, u64)> {
    (
        stage_strategy(),
        controller_strategy(),
        -1.0f64..1.0,
        0.01f64..20.0,
        any::<u64>(),
    )
}

/// `log10` of a record \[s\], of an acceleration \[m/s²\] and of a sample count: each range mixes
/// runnable sizes with sizes far beyond the limit.
fn size_strategy() -> impl Strategy<Value = (f64, f64, f64)> {
    (
        prop_oneof![-3.0f64..0.5, 0.5f64..300.0],
        prop_oneof![-2.0f64..3.0, -300.0f64..-2.0],
        0.0f64..19.0,
    )
}

/// What a case of the simulation property did.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
enum Outcome {
    /// A finite trace, checked sample by sample.
    Ran,
    /// An unstable loop, reported as an error.
    Diverged,
}

/// One case of `never_panics_never_nan_friction_bounded`: a move of `frac` half-travels.
fn simulate_case(
    stage: &Stage,
    controller: &Controller,
    frac: f64,
    accel: f64,
    seed: u64,
) -> Result<Outcome, TestCaseError> {
    let m = PointToPoint::new(frac * 0.5 * stage.travel, accel, None, None).unwrap();
    let n = stage.sample_rate as usize; // 1 s
    let r = Reference::sample(|t| m.sample(t), 0.0, n, stage.sample_rate, m.duration()).unwrap();
    match simulate(stage, controller, &r, seed, &Start::default()) {
        Ok(tr) => {
            let friction = stage.friction.unwrap();
            // LuGre's damping terms may exceed fs while moving (its bristle force is bounded
            // in `lugre_bristle_force_is_bounded`); the others are bounded.
            let bound = match friction {
                Friction::LuGre(_) => f64::INFINITY,
                other => other.force_bound(),
            };
            for k in 0..tr.len() {
                prop_assert!(tr.position[k].is_finite() && tr.velocity[k].is_finite());
                prop_assert!(tr.position[k].abs() <= 10.0 * stage.travel);
                prop_assert!(tr.control[k].is_finite() && tr.integrator[k].is_finite());
                prop_assert!(tr.friction[k].is_finite());
                prop_assert!(tr.friction[k].abs() <= bound * (1.0 + 1e-12));
            }
            Ok(Outcome::Ran)
        }
        // A random gain set may be unstable: that must be reported, never returned as NaN.
        Err(NiasaError::Diverged { time, position, .. }) => {
            prop_assert!(time > 0.0 && time <= 1.0);
            prop_assert!(
                position.is_nan() || position.abs() > 10.0 * stage.travel,
                "{position} m"
            );
            Ok(Outcome::Diverged)
        }
        Err(e) => Err(TestCaseError::fail(format!("unexpected error {e}"))),
    }
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 64, ..ProptestConfig::default() })]

    #[test]
    fn never_panics_never_nan_friction_bounded(
        (stage, controller, frac, accel, seed) in simulation_strategy(),
    ) {
        simulate_case(&stage, &controller, frac, accel, seed)?;
    }

    #[test]
    fn dahl_path_force_is_bounded(
        steps in prop::collection::vec(-1e-5f64..1e-5, 1..300),
        shape in 0.2f64..4.0,
        frac in -1.0f64..1.0,
    ) {
        let d = Dahl::new(8.66e6, 0.64, shape).unwrap();
        let path: Vec<f64> = steps.iter().scan(0.0, |x, s| { *x += s; Some(*x) }).collect();
        for f in d.force_along_path(&path, &[], frac * 0.64).unwrap() {
            prop_assert!(f.is_finite() && f.abs() <= 0.64 * (1.0 + 1e-12));
        }
    }

    #[test]
    fn chains_never_panic_and_lanes_match(
        stage in stage_strategy(),
        controller in controller_strategy(),
        steps in prop::collection::vec((-1.0f64..1.0, 1e5f64..3e7, 0.05f64..3.0), 1..5),
        accel in 0.5f64..20.0,
        seed in any::<u64>(),
    ) {
        let chain = Chain {
            start: 0.0,
            steps: steps
                .iter()
                .map(|&(frac, stiffness, force)| ChainStep {
                    target: frac * 0.5 * stage.travel,
                    friction: stage
                        .friction
                        .map(|f| f.scaled(stiffness / 8.66e6, force / 0.64).unwrap()),
                    recorded: true,
                })
                .collect(),
        };
        let settings = ChainSettings {
            step_move: StepMove { accel, vmax: None, jerk: None, snap: None, record: 0.05 },
            tolerances: vec![3e-9, 1e-7],
            metrics: MetricSettings { in_position_tol: 3e-9, in_position_window: 0.01 },
            controller_precision: Precision::F64,
        };
        let alone = run_chain(&stage, &settings, &controller, &chain, seed);
        let lanes = run_chains(&stage, &settings, &[(controller, &chain, seed); 5]);
        match (alone, lanes) {
            (Ok(a), Ok(l)) => {
                prop_assert_eq!(a.len(), steps.len());
                for m in &a {
                    prop_assert!(m.overshoot >= 0.0 && m.overshoot.is_finite());
                    prop_assert!(m.peak_error >= 0.0 && m.peak_error.is_finite());
                    prop_assert!(m.settling.iter().all(|t| t.is_nan() || *t >= 0.0));
                    prop_assert!(m.in_position_noise.is_nan() || m.in_position_noise >= 0.0);
                }
                for lane in &l {
                    prop_assert_eq!(format!("{a:?}"), format!("{lane:?}"));
                }
            }
            (Err(NiasaError::Diverged { .. }), Err(NiasaError::Diverged { .. })) => {}
            (a, l) => prop_assert!(false, "alone {a:?} but in lanes {l:?}"),
        }
    }

    /// Sizes from user input (record, acceleration, sample counts) of any magnitude are an
    /// error or a result, never a panic or an abort (issue 11). Fails if a size the limit
    /// admits is refused, or one beyond it is not (each range mixes runnable and huge values:
    /// see `size_cases_reach_every_arm`).
    #[test]
    fn huge_sizes_are_errors_not_aborts((exp_record, exp_accel, exp_n) in size_strategy()) {
        size_case(exp_record, exp_accel, exp_n)?;
    }

    /// Fails if a move plan of any magnitudes is non-finite (as `point_to_point(1e-3,
    /// 1.34e154, jerk=1)` was, its duration infinite: found by the fuzz oracle, issue 18).
    #[test]
    fn move_plans_are_finite(
        exp_d in -12.0f64..1.0,
        exp_a in -300.0f64..300.0,
        exp_v in prop::option::of(-300.0f64..300.0),
        exp_j in prop::option::of(-300.0f64..300.0),
    ) {
        let p = |e: f64| 10f64.powf(e);
        if let Ok(m) = PointToPoint::new(p(exp_d), p(exp_a), exp_v.map(p), exp_j.map(p)) {
            prop_assert!(m.duration().is_finite() && m.duration() > 0.0, "{m:?}");
            prop_assert!(m.peak_velocity.is_finite() && m.peak_accel.is_finite(), "{m:?}");
            let (x, v, a) = m.sample(0.5 * m.duration());
            prop_assert!(x.is_finite() && v.is_finite() && a.is_finite(), "{m:?}");
        }
    }

    /// Fails if a LuGre state's bristle force `sigma0 z` leaves \[-fs, fs\], or its force
    /// exceeds `fs + ((1 + fs/fc) sigma1 + sigma2) |v|` (|dz/dx| <= 1 + fs/fc while
    /// `|sigma0 z| <= fs` and `g(v) >= fc`), along any path and substep length.
    #[test]
    fn lugre_bristle_force_is_bounded(
        steps in prop::collection::vec((-1e-5f64..1e-5, -6.0f64..-3.0), 1..300),
        sigma0 in 1e5f64..3e7,
        sigma1 in 0.0f64..4000.0,
        sigma2 in 0.0f64..20.0,
        fc in 0.05f64..3.0,
        ratio in 1.0f64..1.5,
        vs in 1e-4f64..1e-2,
        frac in -1.0f64..1.0,
    ) {
        let model = LuGre::new(sigma0, sigma1, sigma2, fc, fc * ratio, vs).unwrap();
        let fs = model.fs;
        let mut state = model.state(frac * fs).unwrap();
        for &(dx, log_h) in &steps {
            let h = 10f64.powf(log_h);
            let z0 = state.z();
            state.advance(dx, h);
            let v = (dx / h).abs();
            prop_assert!((sigma0 * state.z()).abs() <= fs * (1.0 + 1e-12));
            prop_assert!((state.z() - z0).abs() <= (1.0 + fs / fc) * dx.abs() * (1.0 + 1e-9));
            let bound = fs + ((1.0 + fs / fc) * sigma1 + sigma2) * v;
            prop_assert!(state.force().abs() <= bound * (1.0 + 1e-9) + 1e-12);
        }
    }
}

/// Which branch a case of `huge_sizes_are_errors_not_aborts` took.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
enum Size {
    /// The chain ran and returned its step's metrics.
    Ran,
    /// The chain's samples exceed the limit: refused as too large.
    Refused,
    /// Admitted but too slow to run here.
    Skipped,
}

/// A chain step longer than this is admitted but not run (slow in a debug build) \[samples\].
const RUN_LIMIT: f64 = 40_000.0;

/// One case of `huge_sizes_are_errors_not_aborts`; returns the chain's branch.
fn size_case(exp_record: f64, exp_accel: f64, exp_n: f64) -> Result<Size, TestCaseError> {
    let stage = Stage::als130h();
    let chain = Chain {
        start: 0.0,
        steps: vec![ChainStep {
            target: 1e-3,
            friction: None,
            recorded: true,
        }],
    };
    let settings = ChainSettings {
        step_move: StepMove {
            accel: 10f64.powf(exp_accel),
            vmax: None,
            jerk: None,
            snap: None,
            record: 10f64.powf(exp_record),
        },
        tolerances: vec![1e-7],
        metrics: MetricSettings {
            in_position_tol: 1e-7,
            in_position_window: 1e-3,
        },
        controller_precision: Precision::F64,
    };
    let samples = (settings.step_move.record + 2.0 * (1e-3 / settings.step_move.accel).sqrt())
        * stage.sample_rate;
    let pid = Pid {
        kp: 1e5,
        ki: 1e6,
        kd: 100.0,
        derivative_cutoff: None,
        kvff: 0.0,
        kaff: 0.0,
        ksff: 0.0,
        feedforward_timing: Default::default(),
    };
    let branch = if samples > niasa_core::error::MAX_SAMPLES as f64 {
        let e = run_chain(&stage, &settings, &Controller::pid(pid), &chain, 0).unwrap_err();
        prop_assert!(matches!(e, NiasaError::TooLarge { .. }), "{e}");
        Size::Refused
    } else if samples <= RUN_LIMIT {
        let m = run_chain(&stage, &settings, &Controller::pid(pid), &chain, 0);
        prop_assert!(m.is_ok(), "{samples} samples refused: {m:?}");
        let m = m.unwrap();
        prop_assert_eq!(m.len(), 1);
        prop_assert!(m[0].peak_error.is_finite() && m[0].peak_error >= 0.0);
        Size::Ran
    } else {
        Size::Skipped
    };
    let n = 10f64.powf(exp_n) as usize;
    if (100_000..=niasa_core::error::MAX_SAMPLES).contains(&n) {
        return Ok(branch); // valid but slow to fill: the small counts stand for them
    }
    match Reference::from_positions(&[0.0], n, stage.sample_rate) {
        Ok(r) => prop_assert_eq!(r.position.len(), n),
        Err(e) => prop_assert!(
            n > niasa_core::error::MAX_SAMPLES && matches!(e, NiasaError::TooLarge { .. }),
            "{e}"
        ),
    }
    Ok(branch)
}

/// Fails if the random stages and controllers never diverge (the `Diverged` arm of
/// `never_panics_never_nan_friction_bounded` dead, as when the amplifier limit kept every loop
/// within ten travels) or rarely run (every case an error).
#[test]
fn simulation_cases_reach_every_arm() {
    let cases = draws(simulation_strategy(), 64);
    let mut count = std::collections::HashMap::new();
    for (stage, controller, frac, accel, seed) in &cases {
        let outcome = simulate_case(stage, controller, *frac, *accel, *seed).unwrap();
        *count.entry(outcome).or_insert(0) += 1;
    }
    let (ran, diverged) = (count.get(&Outcome::Ran), count.get(&Outcome::Diverged));
    eprintln!("ran {ran:?}, diverged {diverged:?} of 64");
    assert!(ran.is_some_and(|&n| n >= 16) && diverged.is_some_and(|&n| n >= 2));
    // 60 and 4 of 64
}

/// Fails if the size strategies never run a chain (as when `10^(-3..300)` s of record took the
/// refusal branch in 639 of 640 cases) or never reach the limit.
#[test]
fn size_cases_reach_every_arm() {
    let cases = draws(size_strategy(), 64);
    let mut count = std::collections::HashMap::new();
    for &(r, a, n) in &cases {
        *count.entry(size_case(r, a, n).unwrap()).or_insert(0) += 1;
    }
    eprintln!("{count:?}");
    assert!(count.get(&Size::Ran).is_some_and(|&n| n >= 10), "{count:?}");
    assert!(
        count.get(&Size::Refused).is_some_and(|&n| n >= 10),
        "{count:?}"
    );
}
