//! The f64 laws of niasa-control as a drive calls them (`update`: counts, the reference in
//! metres) against niasa-core's controllers (the same laws fed the loop's metres through
//! `LawState`, `Sensor::read_meters`), bit for bit.

use niasa_control::{
    update, DisturbanceObserverParams, DitherParams, ElastoplasticModel, FeedforwardDrive,
    FrictionFeedforwardParams, FrictionObserverParams, GmsModel, HigsParams, ImpulsiveParams, Law,
    Loop, LuGreModel, NiasaParams, NpidParams, PidGains, PidParams, Reference, ResetMode,
    ResetPidParams, Start, VariableGainParams,
};
use niasa_core::control::{
    ControlLaw, ControlStart, ControlState, DisturbanceObserver, Dither, FeedforwardTiming,
    FrictionObserver, Higs, ImpulsiveControl, Npid, Precision, ResetPid, VariableGainIntegral,
};
use niasa_core::{Niasa, Pid};

const RES: f64 = 4e-6 / 65536.0;
const PERIOD: f64 = 1.0 / 8000.0;
const LIMIT: f64 = 12.0;

/// A small deterministic generator (xorshift64*), uniform in [0, 1).
struct Rng(u64);
impl Rng {
    fn next(&mut self) -> f64 {
        self.0 ^= self.0 >> 12;
        self.0 ^= self.0 << 25;
        self.0 ^= self.0 >> 27;
        (self.0.wrapping_mul(0x2545_f491_4f6c_dd1d) >> 11) as f64 / (1u64 << 53) as f64
    }
}

/// A settling-like record: the reference ramps then holds; the reading follows it with a
/// decaying, noisy error of a few hundred counts, crossing zero often.
fn record(seed: u64, n: usize) -> Vec<(f64, i64, f64, f64)> {
    let mut rng = Rng(seed);
    (0..n)
        .map(|k| {
            let t = k as f64 * PERIOD;
            let r = 1e-3 * (t / 0.05).min(1.0) + 3.1e-9;
            let err = 400.0 * (-t / 0.02).exp() * (t * 900.0).cos() + 6.0 * (rng.next() - 0.5);
            let counts = ((r / RES) - err).round() as i64;
            let vff = if t < 0.05 { 0.02 } else { 0.0 };
            let aff = 3.0 * (rng.next() - 0.5);
            (r, counts, vff, aff)
        })
        .collect()
}

fn gains() -> (Pid, PidGains) {
    let core = Pid {
        kp: 3.2e5,
        ki: 1.1e7,
        kd: 540.0,
        derivative_cutoff: Some(2100.0),
        kvff: 12.5,
        kaff: 2.35,
        ksff: 0.0,
        feedforward_timing: FeedforwardTiming::Interval,
    };
    let ours = PidGains {
        kp: core.kp,
        ki: core.ki,
        kd: core.kd,
        derivative_cutoff: 2100.0,
        kvff: core.kvff,
        kaff: core.kaff,
    };
    (core, ours)
}

const LOOP: Loop = Loop {
    period: PERIOD,
    force_limit: LIMIT,
    resolution: RES,
};

/// Runs both over the same record; panics at the first sample whose commands differ in a bit.
fn same_bits<C: ControlLaw, L: Law<f64>>(core: C, ours: L, friction_model: f64, seed: u64) {
    let rec = record(seed, 4000);
    let (r0, c0) = (rec[0].0, rec[0].1 + 3);
    let m0 = c0 as f64 * RES;
    let start = ControlStart {
        reference: r0,
        measured: m0,
        resolution: RES,
        error: r0 - m0,
        friction_model,
        integral: 0.4,
        delay: 1,
        precision: Precision::F64,
    };
    let mut cs = core.start(PERIOD, LIMIT, &start).unwrap();
    let mut st = ours
        .start(&Start {
            reference: Reference::Meters(r0),
            counts: c0,
            measured: None,
            integral: 0.4,
            friction_model,
        })
        .unwrap();
    for (k, &(r, counts, vff, aff)) in rec.iter().enumerate() {
        let u_core = cs.step(r, vff, aff, 0.0, counts as f64 * RES);
        let u = update(&ours, &mut st, Reference::Meters(r), counts, vff, aff);
        assert_eq!(u.to_bits(), u_core.to_bits(), "sample {k}: {u} vs {u_core}");
    }
}

/// Fails if the PID+AFF's operation order (error, integral clamp, derivative filter, sum,
/// feedforward) differs from niasa-core's in any bit.
#[test]
fn pid_with_feedforward_matches_core() {
    let (core, ours) = gains();
    same_bits(core, PidParams::new(&ours, &LOOP).unwrap(), 0.0, 1);
    let unfiltered = Pid {
        derivative_cutoff: None,
        ..core
    };
    let g = PidGains {
        derivative_cutoff: 0.0,
        ..ours
    };
    same_bits(unfiltered, PidParams::new(&g, &LOOP).unwrap(), 0.0, 2);
}

/// Fails if NIASA's Dahl model (increment, reversal, exp update, slope) or its integral gain
/// differs from niasa-core's in any bit, for the exponential and a non-unit shape.
#[test]
fn niasa_matches_core() {
    let (core, ours) = gains();
    for (shape, f0, seed) in [(1.0, 0.2, 3), (1.7, -0.3, 4), (0.6, 0.0, 5)] {
        let c = Niasa::new(core, 0.01, 8.66e6, 0.64, shape).unwrap();
        let l = NiasaParams::new(&ours, &LOOP, 0.01, 8.66e6, 0.64, shape).unwrap();
        same_bits(c, l, f0, seed);
    }
}

/// Fails if a compensator's switching rule or integral arithmetic differs from niasa-core's.
#[test]
fn compensators_match_core() {
    let (pid, g) = gains();
    let band = 150.0 * RES;
    same_bits(
        VariableGainIntegral {
            pid,
            band,
            gain: 4.0,
        },
        VariableGainParams::new(&g, &LOOP, band, 4.0).unwrap(),
        0.0,
        6,
    );
    same_bits(
        Npid {
            pid,
            band,
            gain: 5.0,
        },
        NpidParams::new(&g, &LOOP, band, 5.0).unwrap(),
        0.0,
        7,
    );
    same_bits(
        ImpulsiveControl {
            pid,
            band,
            pulse_width: 3.0 * PERIOD,
            stiffness: 2e6,
            rest: 5.0 * PERIOD,
        },
        ImpulsiveParams::new(&g, &LOOP, band, 3.0 * PERIOD, 2e6, 5.0 * PERIOD).unwrap(),
        0.0,
        15,
    );
    same_bits(
        Higs {
            pid,
            omega_h: 30.0,
            k_h: 4e5,
            band,
        },
        HigsParams::new(&g, &LOOP, 30.0, 4e5, band).unwrap(),
        0.0,
        8,
    );
    for (q_order, proper, integral) in [(2, false, 1.0), (3, true, 0.0), (1, true, 0.5)] {
        let dob = DisturbanceObserver {
            pid,
            mass: 1.8,
            bandwidth_hz: 150.0,
            integral,
            q_order,
            proper,
        };
        let ours = DisturbanceObserverParams::new(
            &g,
            &LOOP,
            1.8,
            150.0,
            integral,
            q_order as u32,
            proper,
            1,
        )
        .unwrap();
        same_bits(dob, ours, 0.0, 10 + q_order as u64);
    }
    let ms =
        niasa_core::MaxwellSlip::matching(&niasa_core::Dahl::new(8.66e6, 0.64, 1.0).unwrap(), 8)
            .unwrap();
    for (gain, f0) in [(0.0, 0.0), (100.0, 0.3), (40.0, -0.64)] {
        let ours =
            FrictionObserverParams::new(&g, &LOOP, ms.stiffness(), ms.slip_force(), gain).unwrap();
        let core = FrictionObserver {
            pid,
            model: ms,
            gain,
        };
        same_bits(core, ours, f0, 30);
    }
    for fade in [0.0, 0.004] {
        let band = 2e3 * RES;
        let dither = Dither {
            pid,
            amplitude: 0.05,
            frequency_hz: 700.0,
            off_band: band,
            off_hold: 0.002,
            fade,
        };
        let ours = DitherParams::new(&g, &LOOP, 0.05, 700.0, band, 0.002, fade).unwrap();
        same_bits(dither, ours, 0.0, 20);
    }
    for (mode, ours) in [
        (niasa_core::control::ResetMode::Every, ResetMode::Every),
        (niasa_core::control::ResetMode::Dwell, ResetMode::Dwell),
        (
            niasa_core::control::ResetMode::OncePerMove,
            ResetMode::OncePerMove,
        ),
    ] {
        same_bits(
            ResetPid {
                pid,
                band,
                mode,
                dwell: 0.003,
                fraction: 0.7,
            },
            ResetPidParams::new(&g, &LOOP, band, ours, 0.003, 0.7).unwrap(),
            0.0,
            9,
        );
    }
}

/// Fails if friction feedforward's model (Dahl of shapes 1 and 1.5, Maxwell-slip, LuGre, GMS,
/// elastoplastic), its drive
/// (the measured or the reference increments, none at the first sample) or its sum with the
/// PID differs from niasa-core's in any bit.
#[test]
fn friction_feedforward_matches_core() {
    use niasa_core::control::{Drive, FrictionFeedforward};
    use niasa_core::friction::{
        Dahl, Elastoplastic, Friction, GeneralizedMaxwellSlip, LuGre, MaxwellSlip,
    };
    let (pid, g) = gains();
    let mut seed = 30;
    for drive in [Drive::Measured, Drive::Reference] {
        let ours_drive = match drive {
            Drive::Measured => FeedforwardDrive::Measured,
            Drive::Reference => FeedforwardDrive::Reference,
        };
        for shape in [1.0, 1.5] {
            let dahl = Dahl::new(4e6, 0.6, shape).unwrap();
            let core = FrictionFeedforward {
                pid,
                model: Friction::Dahl(dahl),
                drive,
            };
            let ours =
                FrictionFeedforwardParams::dahl(&g, &LOOP, ours_drive, 4e6, 0.6, shape).unwrap();
            same_bits(core, ours, 0.2, seed);
            seed += 1;
        }
        let ms = MaxwellSlip::matching(&Dahl::new(4e6, 0.6, 1.0).unwrap(), 8).unwrap();
        let core = FrictionFeedforward {
            pid,
            model: Friction::MaxwellSlip(ms),
            drive,
        };
        let (k, f) = (ms.stiffness(), ms.slip_force());
        let ours = FrictionFeedforwardParams::maxwell_slip(&g, &LOOP, ours_drive, k, f).unwrap();
        same_bits(core, ours, -0.1, seed);
        seed += 1;
        let m = LuGreModel {
            sigma0: 8.66e6,
            sigma1: 4e3,
            sigma2: 0.5,
            fc: 0.6,
            fs: 0.8,
            vs: 1e-3,
        };
        let lugre = LuGre::new(m.sigma0, m.sigma1, m.sigma2, m.fc, m.fs, m.vs).unwrap();
        let core = FrictionFeedforward {
            pid,
            model: Friction::LuGre(lugre),
            drive,
        };
        let ours = FrictionFeedforwardParams::lugre(&g, &LOOP, ours_drive, &m).unwrap();
        same_bits(core, ours, 0.7, seed);
        seed += 1;
        let gm = GmsModel {
            sigma1: 3e3,
            sigma2: 0.5,
            vs: 1e-3,
            fs_ratio: 1.3,
            attraction: 600.0,
        };
        let dahl = Dahl::new(4e6, 0.6, 1.0).unwrap();
        let (s1, s2, vs, ratio, c) = (gm.sigma1, gm.sigma2, gm.vs, gm.fs_ratio, gm.attraction);
        let gms = GeneralizedMaxwellSlip::matching(&dahl, 8, s1, s2, vs, ratio, c).unwrap();
        let core = FrictionFeedforward {
            pid,
            model: Friction::GeneralizedMaxwellSlip(gms),
            drive,
        };
        let elements = (gms.elements.stiffness(), gms.elements.slip_force());
        let ours = FrictionFeedforwardParams::gms(&g, &LOOP, ours_drive, elements, &gm).unwrap();
        same_bits(core, ours, -0.7, seed);
        seed += 1;
        let em = ElastoplasticModel {
            lugre: m,
            z_ba: 3e-8,
        };
        let l = em.lugre;
        let ep = Elastoplastic::new(l.sigma0, l.sigma1, l.sigma2, l.fc, l.fs, l.vs, em.z_ba);
        let core = FrictionFeedforward {
            pid,
            model: Friction::Elastoplastic(ep.unwrap()),
            drive,
        };
        let ours = FrictionFeedforwardParams::elastoplastic(&g, &LOOP, ours_drive, &em).unwrap();
        same_bits(core, ours, 0.5, seed);
        seed += 1;
    }
}

/// Fails if the count form of the error loses bits in f32 far along the travel: at 50 mm
/// (8.2e8 counts) the integer error is exact, the metre form's is not.
#[test]
fn count_error_is_exact_in_f32_far_along_the_travel() {
    let (_, g) = gains();
    let law = PidParams::<f32>::new(
        &PidGains {
            ki: 0.0,
            kd: 0.0,
            kvff: 0.0,
            kaff: 0.0,
            ..g
        },
        &LOOP,
    )
    .unwrap();
    let r = (50e-3 / RES) as i64;
    let meas = r - 7;
    let start = Start::at_rest(Reference::Counts(r), meas);
    let mut st = law.start(&start).unwrap();
    let u = update(&law, &mut st, Reference::Counts(r), meas, 0.0, 0.0);
    assert_eq!(u, law.kp * (7.0 * law.resolution));
    let mut st = law
        .start(&Start::at_rest(Reference::Meters(0.05), meas))
        .unwrap();
    let um = update(
        &law,
        &mut st,
        Reference::Meters(r as f32 * law.resolution),
        meas,
        0.0,
        0.0,
    );
    assert_ne!(um, u, "the metre form in f32 should lose the 7-count error");
}
