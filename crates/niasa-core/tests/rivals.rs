//! Issue 23: the mended rules of the compensators and the new laws, each on a case whose answer is
//! known. The laws' old forms are replayed against a transcription of niasa 0.2's arithmetic on
//! the same inputs (open loop, so the check does not depend on the plant).

use niasa_core::control::{
    ControlLaw, ControlStart, ControlState, DisturbanceObserver, Dither, Drive,
    FrictionFeedforward, FrictionObserver, Higs, ImpulsiveControl, Npid, ResetMode, ResetPid,
};
use niasa_core::friction::{FrictionModel, FrictionState, MaxwellSlip};
use niasa_core::{
    simulate, Controller, Dahl, Friction, Pid, PointToPoint, Reference, Stage, Start, Trace,
};

mod common;
use common::factory;

const T: f64 = 1.0 / 8000.0;
const LIMIT: f64 = 10.0;

/// A reference that moves, then holds, twice, and a measurement that follows it with a
/// decaying, sign-changing error of a few tens of nm (samples `(r, x_m)` \[m\]).
fn inputs() -> Vec<(f64, f64)> {
    let mut out = Vec::new();
    let mut r = 0.0;
    for k in 0..4000usize {
        let phase = k % 2000;
        if phase < 400 {
            r += 1e-8;
        }
        let since = phase.saturating_sub(400) as f64;
        let e = 60e-9 * (-since / 300.0).exp() * (0.02 * since + 0.3 * (k as f64).sin()).cos();
        out.push((r, r - e));
    }
    out
}

fn outputs<L: ControlLaw>(law: &L) -> Vec<u64> {
    let mut s = law
        .start(T, LIMIT, &ControlStart::default())
        .expect("valid law");
    inputs()
        .iter()
        .map(|&(r, x)| s.step(r, 0.0, 0.0, 0.0, x).to_bits())
        .collect()
}

/// niasa 0.2's PID arithmetic (integral, filtered derivative), to replay the old laws.
struct OldPid {
    integral: f64,
    derivative: f64,
    prev: f64,
    alpha: f64,
    kd_gain: f64,
}

impl OldPid {
    fn new(pid: &Pid) -> Self {
        let alpha = (-2.0 * std::f64::consts::PI * pid.derivative_cutoff.unwrap() * T).exp();
        Self {
            integral: 0.0,
            derivative: 0.0,
            prev: 0.0,
            alpha,
            kd_gain: pid.kd * (1.0 - alpha) / T,
        }
    }
    fn step(&mut self, pid: &Pid, e: f64, gain_t: f64) -> f64 {
        self.integral = (self.integral + gain_t * e).clamp(-LIMIT, LIMIT);
        self.derivative = self.alpha * self.derivative + self.kd_gain * (e - self.prev);
        self.prev = e;
        pid.kp * e + self.integral + self.derivative
    }
}

#[test]
fn strict_observer_with_the_integral_kept_is_niasa_0_2s_observer_bit_for_bit() {
    // Fails if the proper/strict switch, the integral factor or the Q cascade changed the old
    // arithmetic.
    let pid = factory();
    let (mass, f) = (1.8, 40.0);
    let a = (-2.0 * std::f64::consts::PI * f * T).exp();
    let mut old = OldPid::new(&pid);
    let (mut q1, mut q2, mut input) = (0.0, 0.0, 0.0);
    let mut x = [0.0; 3];
    let mut u_hist: Vec<f64> = vec![0.0; 2];
    let want: Vec<u64> = inputs()
        .iter()
        .enumerate()
        .map(|(k, &(r, xm))| {
            x = [xm, x[0], x[1]];
            q2 = a * q2 + (1.0 - a) * q1;
            q1 = a * q1 + (1.0 - a) * input;
            if k >= 2 {
                let n = u_hist.len();
                let accel = mass / (T * T) * (x[0] - 2.0 * x[1] + x[2]);
                input = accel - 0.5 * (u_hist[n - 1] + u_hist[n - 2]);
            }
            let u = old.step(&pid, r - xm, pid.ki * T) - q2;
            u_hist.push(u);
            u.to_bits()
        })
        .collect();
    assert_eq!(outputs(&DisturbanceObserver::strict(pid, mass, f)), want);
}

#[test]
fn every_crossing_full_reset_is_niasa_0_2s_reset_bit_for_bit() {
    // Fails if the modes, the dwell or the partial reset changed Clegg's law.
    let pid = factory();
    let band = 30e-9;
    let mut old = OldPid::new(&pid);
    let want: Vec<u64> = inputs()
        .iter()
        .map(|&(r, xm)| {
            let e = r - xm;
            let u = if e * old.prev < 0.0 && e.abs() < band {
                old.integral = 0.0;
                old.step(&pid, e, 0.0)
            } else {
                old.step(&pid, e, pid.ki * T)
            };
            u.to_bits()
        })
        .collect();
    assert_eq!(outputs(&ResetPid::every(pid, band)), want);
}

#[test]
fn dither_without_fade_is_niasa_0_2s_dither_bit_for_bit() {
    // Fails if the fade-out or the shared end-of-move detector changed the old switching.
    let pid = factory();
    let (amp, freq, off_band, hold) = (0.3, 1000.0, 20e-9, 40usize);
    let law = Dither {
        pid,
        amplitude: amp,
        frequency_hz: freq,
        off_band,
        off_hold: hold as f64 * T,
        fade: 0.0,
    };
    let mut old = OldPid::new(&pid);
    let (mut refs, mut on, mut phase, mut inside) = ([f64::NAN; 2], false, 0usize, 0usize);
    let want: Vec<u64> = inputs()
        .iter()
        .map(|&(r, xm)| {
            let e = r - xm;
            if r == refs[0] && refs[0] != refs[1] && !refs[1].is_nan() {
                (on, phase, inside) = (true, 0, 0);
            }
            refs = [r, refs[0]];
            if on {
                inside = if e.abs() < off_band { inside + 1 } else { 0 };
                if inside >= hold {
                    on = false;
                }
            }
            let mut u = old.step(&pid, e, pid.ki * T);
            if on {
                u += amp * libm::sin(2.0 * std::f64::consts::PI * freq * T * phase as f64);
                phase += 1;
            }
            u.to_bits()
        })
        .collect();
    assert_eq!(outputs(&law), want);
}

/// Reset samples (the integral kept from the previous sample, no accumulation) of `law`.
fn resets(law: &ResetPid) -> Vec<usize> {
    let mut s = law.start(T, LIMIT, &ControlStart::default()).unwrap();
    let mut out = Vec::new();
    for (k, &(r, x)) in inputs().iter().enumerate() {
        let before = s.integral();
        let prev_e = s.pid().prev_error;
        s.step(r, 0.0, 0.0, 0.0, x);
        let e = r - x;
        let plain = (before + law.pid.ki * T * e).clamp(-LIMIT, LIMIT);
        if s.integral() != plain {
            assert_eq!(
                s.integral(),
                before - law.fraction * before,
                "sample {k}: a reset keeps (1 - fraction) of the integral"
            );
            assert!(e * prev_e < 0.0 && e.abs() < law.band, "sample {k}");
            out.push(k);
        }
    }
    out
}

#[test]
fn reset_modes_fire_exactly_where_documented() {
    // Fails if once-per-move fires twice in a hold or during a move, or dwell fires early.
    let band = 30e-9;
    let every = resets(&ResetPid::every(factory(), band));
    assert!(every.len() > 6, "{every:?}");
    // The moves end at samples 400 and 2400 (the reference stops changing there).
    let once = resets(&ResetPid {
        mode: ResetMode::OncePerMove,
        fraction: 0.5,
        ..ResetPid::every(factory(), band)
    });
    let first_after = |end: usize| *every.iter().find(|&&k| k >= end).unwrap();
    assert_eq!(once, vec![first_after(400), first_after(2400)]);
    let dwell = 200;
    let timed = resets(&ResetPid {
        mode: ResetMode::Dwell,
        dwell: dwell as f64 * T,
        ..ResetPid::every(factory(), band)
    });
    let mut want: Vec<usize> = Vec::new();
    for &k in &every {
        if want.last().is_none_or(|&last| k - last >= dwell) {
            want.push(k);
        }
    }
    // Dwell's integral path differs from every's only at the resets it skips; the crossings
    // are of the input error, which is the same.
    assert_eq!(timed, want);
    assert!(timed.len() < every.len());
}

#[test]
fn dither_fades_out_linearly_with_no_step_at_switch_off() {
    // Fails if the dither still ends abruptly (a step of the full amplitude) or fades at the
    // wrong rate.
    let pid = factory();
    let (amp, n) = (0.3, 80usize);
    let law = Dither {
        pid,
        amplitude: amp,
        frequency_hz: 1000.0,
        off_band: 20e-9,
        off_hold: 40.0 * T,
        fade: n as f64 * T,
    };
    let base = outputs(&pid);
    let got = outputs(&law);
    let d: Vec<f64> = got
        .iter()
        .zip(&base)
        .map(|(a, b)| f64::from_bits(*a) - f64::from_bits(*b))
        .collect();
    let last = d.iter().rposition(|v| v.abs() > 1e-9).unwrap();
    // The envelope over the last n samples is 1 - j/n: the force's largest value there is
    // below amp (j/n + 1/n) near the end.
    for j in 0..n {
        let k = last + 1 - n + j;
        assert!(
            d[k].abs() <= amp * (1.0 - j as f64 / n as f64) + 1e-6,
            "sample {k}"
        );
    }
    assert!(d[last].abs() <= amp / n as f64 + 1e-6);
    assert!(d[last + 1..].iter().all(|v| v.abs() < 1e-9));
}

#[test]
fn observer_integral_factor_scales_the_pids_integral_rate_exactly() {
    // Fails if `integral` is not the factor on kI (0 drops the integral entirely).
    for factor in [0.0, 0.5] {
        let law = DisturbanceObserver {
            integral: factor,
            q_order: 2,
            proper: true,
            ..DisturbanceObserver::strict(factory(), 1.8, 40.0)
        };
        let mut s = law.start(T, LIMIT, &ControlStart::default()).unwrap();
        let ki_t = factory().ki * T * factor;
        for &(r, x) in &inputs() {
            let before = s.integral();
            s.step(r, 0.0, 0.0, 0.0, x);
            assert_eq!(s.integral(), before + ki_t * (r - x));
        }
    }
}

fn quiet_hold(bias: f64) -> (Stage, Reference) {
    let stage = Stage {
        friction: None,
        sensor_noise: 0.0,
        force_noise: 0.0,
        bias_force: bias,
        encoder_resolution: 0.0,
        ..Stage::als130h()
    };
    let hold = Reference {
        position: vec![0.0; 4000],
        velocity: vec![0.0; 4000],
        acceleration: vec![0.0; 4000],
        ..Reference::default()
    };
    (stage, hold)
}

#[test]
fn proper_q_follows_its_recursion_on_a_bias_one_sample_per_stage_ahead_of_strict_q() {
    // Fails if the proper stages still wait a sample, or the cascade order is wrong.
    let bias = 0.2;
    let (stage, hold) = quiet_hold(bias);
    let pid = Pid {
        ki: 0.0,
        ..factory()
    };
    let f = 50.0;
    let a = (-2.0 * std::f64::consts::PI * f * stage.period()).exp();
    for order in 1..=3usize {
        let law = DisturbanceObserver {
            q_order: order,
            proper: true,
            integral: 0.0,
            ..DisturbanceObserver::strict(pid, stage.mass, f)
        };
        let tr = simulate(
            &stage,
            &Controller::DisturbanceObserver(law),
            &hold,
            0,
            &Start::default(),
        )
        .unwrap();
        let mut q = vec![0.0; order];
        for (k, &got) in tr.friction_model.iter().enumerate() {
            let mut x = if k >= 2 { bias } else { 0.0 };
            for y in q.iter_mut() {
                *y = a * *y + (1.0 - a) * x;
                x = *y;
            }
            assert!(
                (got - x).abs() <= 1e-6 * bias,
                "order {order}, sample {k}: {got} vs {x}"
            );
        }
        assert!(tr.error.last().unwrap().abs() < 1e-12);
    }
}

fn run(c: Controller) -> Trace {
    let stage = Stage::als130h();
    let m = PointToPoint::new(1e-3, 1.0, None, None).unwrap();
    let n = (0.1 * stage.sample_rate) as usize;
    let r = Reference::sample(|t| m.sample(t), 0.0, n, stage.sample_rate, m.duration()).unwrap();
    simulate(&stage, &c, &r, 1, &Start::default()).unwrap()
}

#[test]
fn npid_with_unit_gain_or_zero_band_is_the_base_pid_bit_for_bit() {
    // Fails if the schedule adds anything to kI T when it should not.
    let pid = factory();
    let base: Vec<u64> = run(Controller::Pid(pid))
        .control
        .iter()
        .map(|v| v.to_bits())
        .collect();
    for (band, gain) in [(1e-6, 1.0), (0.0, 8.0)] {
        let tr = run(Controller::Npid(Npid { pid, band, gain }));
        let got: Vec<u64> = tr.control.iter().map(|v| v.to_bits()).collect();
        assert_eq!(got, base, "band {band}, gain {gain}");
    }
}

#[test]
fn npid_integrates_at_its_documented_schedule() {
    // Fails if the schedule is not 1 + (gain - 1)(1 - |e|/band) inside the band, 1 outside.
    let (band, gain) = (40e-9, 9.0);
    let law = Npid {
        pid: factory(),
        band,
        gain,
    };
    let mut s = law.start(T, LIMIT, &ControlStart::default()).unwrap();
    let ki_t = factory().ki * T;
    let (mut inside, mut outside) = (0, 0);
    for &(r, x) in &inputs() {
        let before = s.integral();
        s.step(r, 0.0, 0.0, 0.0, x);
        let e: f64 = r - x;
        let g = if e.abs() < band {
            inside += 1;
            1.0 + (gain - 1.0) * (1.0 - e.abs() / band)
        } else {
            outside += 1;
            1.0
        };
        let want = before + ki_t * g * e;
        assert!((s.integral() - want).abs() <= 1e-12 * (1.0 + want.abs()));
    }
    assert!(inside > 100 && outside > 100, "{inside} {outside}");
}

#[test]
fn higs_keeps_its_sector_inside_the_band_and_integrates_linearly_outside() {
    // Fails if the projection lets e·I leave [0, k_h e²] inside the band, or touches the
    // integral outside it.
    let pid = factory();
    let (k_h, band) = (4e5, 45e-9);
    let law = Higs {
        pid,
        omega_h: pid.ki / k_h,
        k_h,
        band,
    };
    let mut s = law.start(T, LIMIT, &ControlStart::default()).unwrap();
    let rate_t = law.omega_h * k_h * T;
    let (mut clamped, mut free) = (0, 0);
    for &(r, x) in &inputs() {
        let before = s.integral();
        s.step(r, 0.0, 0.0, 0.0, x);
        let (e, i): (f64, f64) = (r - x, s.integral());
        if e.abs() < band {
            assert!(
                e * i >= 0.0 && e * i <= k_h * e * e * (1.0 + 1e-12),
                "{e} {i}"
            );
            if i != before + rate_t * e {
                clamped += 1;
            }
        } else {
            assert_eq!(i, before + rate_t * e);
            free += 1;
        }
    }
    assert!(clamped > 10 && free > 100, "{clamped} {free}");
}

#[test]
fn higs_with_zero_band_and_the_pids_rate_is_the_base_pid_bit_for_bit() {
    // Fails if the HIGS integrator differs from the PID's when the sector never applies.
    let pid = factory();
    let k_h = 524288.0; // a power of two: omega_h · k_h is ki exactly
    let law = Higs {
        pid,
        omega_h: pid.ki / k_h,
        k_h,
        band: 0.0,
    };
    let base: Vec<u64> = run(Controller::Pid(pid))
        .control
        .iter()
        .map(|v| v.to_bits())
        .collect();
    let got: Vec<u64> = run(Controller::Higs(law))
        .control
        .iter()
        .map(|v| v.to_bits())
        .collect();
    assert_eq!(got, base);
}

fn slip() -> MaxwellSlip {
    MaxwellSlip::matching(&Dahl::new(4e6, 0.6, 1.0).unwrap(), 8).unwrap()
}

#[test]
fn friction_observer_without_correction_is_measured_feedforward_bit_for_bit() {
    // Fails if the observer's drive is not the measured increment when gain = 0.
    let pid = factory();
    let ff = FrictionFeedforward {
        pid,
        model: Friction::MaxwellSlip(slip()),
        drive: Drive::Measured,
    };
    let obs = FrictionObserver {
        pid,
        model: slip(),
        gain: 0.0,
    };
    assert_eq!(outputs(&obs), outputs(&ff));
}

#[test]
fn friction_observer_correction_drives_the_model_by_gain_t_e() {
    // Fails if the correction is not `T gain e` added to the measured increment: the model
    // force is the Maxwell-slip model's along the path Σ (Δx_m + T gain e).
    let pid = factory();
    let gain = 100.0;
    let obs = FrictionObserver {
        pid,
        model: slip(),
        gain,
    };
    let mut s = obs.start(T, LIMIT, &ControlStart::default()).unwrap();
    let mut m = slip().state(0.0).unwrap();
    let mut prev = 0.0;
    for &(r, x) in &inputs() {
        s.step(r, 0.0, 0.0, 0.0, x);
        m.advance((x - prev) + gain * T * (r - x), T);
        prev = x;
        assert_eq!(s.model_force().to_bits(), m.force().to_bits());
    }
}

fn impulsive(band: f64, stiffness: f64) -> ImpulsiveControl {
    ImpulsiveControl {
        pid: factory(),
        band,
        pulse_width: 5.0 * T,
        stiffness,
        rest: 7.0 * T,
    }
}

#[test]
fn impulsive_with_zero_band_or_zero_height_is_the_base_pid_bit_for_bit() {
    // Fails if the law adds anything (even a signed zero) when no pulse can fire.
    let base: Vec<u64> = run(Controller::Pid(factory()))
        .control
        .iter()
        .map(|v| v.to_bits())
        .collect();
    for (band, stiffness) in [(0.0, 4e6), (1e-6, 0.0)] {
        let law = impulsive(band, stiffness);
        let tr = run(Controller::ImpulsiveControl(law));
        let got: Vec<u64> = tr.control.iter().map(|v| v.to_bits()).collect();
        assert_eq!(got, base, "band {band}, stiffness {stiffness}");
        assert_eq!(outputs(&law), outputs(&factory()));
    }
}

#[test]
fn impulsive_pulses_fire_exactly_where_and_for_as_long_as_documented() {
    // Fails if a pulse fires during a move, lasts other than round(pulse_width/T) samples, rests
    // other than round(rest/T) samples, has another height than stiffness·e at its firing
    // sample, survives the next move's start, or changes the PID's own arithmetic.
    let stiffness = 2e6;
    let law = impulsive(1.0, stiffness); // a band every error is inside
    let (n, rest) = (5, 7);
    let mut s = law.start(T, LIMIT, &ControlStart::default()).unwrap();
    let mut pid = factory().start(T, LIMIT, &ControlStart::default()).unwrap();
    let inp = inputs();
    // The moves end at samples 400 and 2400; the reference moves again from sample 2000.
    let mut want = vec![0.0; inp.len()];
    for (end, cut) in [(400usize, 2000usize), (2400, inp.len())] {
        let mut k_f = end;
        while k_f < cut {
            let (r, x) = inp[k_f];
            for w in want.iter_mut().take((k_f + n).min(cut)).skip(k_f) {
                *w = stiffness * (r - x);
            }
            k_f += n + rest;
        }
    }
    for (k, &(r, x)) in inp.iter().enumerate() {
        let u = s.step(r, 0.0, 0.0, 0.0, x);
        let base = pid.step(r, 0.0, 0.0, 0.0, x);
        let (law, st) = s.f64().expect("f64");
        assert_eq!(law.pulse(st), want[k], "sample {k}");
        let expected = if want[k] != 0.0 { base + want[k] } else { base };
        assert_eq!(u.to_bits(), expected.to_bits(), "sample {k}");
    }
    // 1600 samples of hold: 133 whole periods of 12 samples, then a pulse cut after 4 samples.
    assert_eq!(
        want[400..2000].iter().filter(|&&w| w != 0.0).count(),
        133 * 5 + 4
    );
    assert!(want[..400].iter().all(|&w| w == 0.0) && want[2000..2400].iter().all(|&w| w == 0.0));
}

#[test]
fn impulsive_refuses_a_pulse_shorter_than_a_sample_and_names_bad_parameters() {
    // Fails if a sub-sample pulse silently never fires, or an error names the wrong parameter.
    let start = ControlStart::default();
    let short = ImpulsiveControl {
        pulse_width: 0.4 * T,
        ..impulsive(1e-7, 1e6)
    };
    let err = short.start(T, LIMIT, &start).unwrap_err().to_string();
    assert!(err.contains("pulse_width") && err.contains(" s:"), "{err}");
    for (law, name, unit) in [
        (
            ImpulsiveControl {
                band: -1e-9,
                ..impulsive(0.0, 1e6)
            },
            "band",
            " m:",
        ),
        (
            ImpulsiveControl {
                stiffness: f64::NAN,
                ..impulsive(1e-7, 0.0)
            },
            "stiffness",
            "N/m",
        ),
        (
            ImpulsiveControl {
                rest: -1.0,
                ..impulsive(1e-7, 1e6)
            },
            "rest",
            " s:",
        ),
        (
            ImpulsiveControl {
                pulse_width: 0.0,
                ..impulsive(1e-7, 1e6)
            },
            "pulse_width",
            " s:",
        ),
    ] {
        let err = law.validate().unwrap_err().to_string();
        assert!(err.contains(name) && err.contains(unit), "{err}");
    }
}
