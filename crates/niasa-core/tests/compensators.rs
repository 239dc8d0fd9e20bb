//! The friction compensators of the control family, each on a case whose answer is known.

use niasa_core::control::{
    DisturbanceObserver, Dither, Drive, FrictionFeedforward, ResetPid, VariableGainIntegral,
};
use niasa_core::{
    simulate, Controller, Dahl, Friction, Pid, PointToPoint, Reference, Stage, Start, Trace,
};

fn factory() -> Pid {
    Pid {
        kp: 4.18e5,
        ki: 4.18e7,
        kd: 894.0,
        derivative_cutoff: Some(500.0),
        kvff: 0.0,
        kaff: 0.0,
        ksff: 0.0,
        feedforward_timing: Default::default(),
    }
}

fn quiet(friction: Option<Friction>) -> Stage {
    Stage {
        friction,
        sensor_noise: 0.0,
        force_noise: 0.0,
        encoder: niasa_core::encoder::Encoder { resolution: 0.0 },
        ..Stage::als130h()
    }
}

fn run(stage: &Stage, c: Controller, distance: f64, seconds: f64) -> Trace {
    let m = PointToPoint::new(distance, 1.0, None, None).unwrap();
    let n = (seconds * stage.sample_rate) as usize;
    let r = Reference::sample(|t| m.sample(t), 0.0, n, stage.sample_rate, m.duration()).unwrap();
    simulate(stage, &c, &r, 1, &Start::default()).unwrap()
}

fn bits(t: &Trace) -> Vec<u64> {
    [
        &t.position,
        &t.control,
        &t.integrator,
        &t.current,
        &t.measured,
    ]
    .iter()
    .flat_map(|c| c.iter().map(|v| (v + 0.0).to_bits()))
    .collect()
}

#[test]
fn degenerate_parameters_are_the_base_pid_bit_for_bit() {
    let stage = Stage::als130h();
    let base = bits(&run(&stage, Controller::Pid(factory()), 1e-3, 0.1));
    let pid = factory();
    for c in [
        Controller::ResetPid(ResetPid::every(pid, 0.0)),
        Controller::VariableGainIntegral(VariableGainIntegral {
            pid,
            band: 1e-6,
            gain: 1.0,
        }),
        Controller::VariableGainIntegral(VariableGainIntegral {
            pid,
            band: 0.0,
            gain: 5.0,
        }),
        Controller::Dither(Dither {
            pid,
            amplitude: 0.0,
            frequency_hz: 300.0,
            off_band: 3e-9,
            off_hold: 5e-3,
            fade: 0.0,
        }),
    ] {
        assert_eq!(bits(&run(&stage, c, 1e-3, 0.1)), base, "{c:?}");
    }
}

#[test]
fn reset_zeroes_the_integrator_exactly_at_sign_changes_inside_the_band() {
    let stage = Stage::als130h();
    let band = 20e-9;
    let c = Controller::ResetPid(ResetPid::every(factory(), band));
    let tr = run(&stage, c, 1e-3, 0.4);
    let (mut inside, mut outside) = (0, 0);
    for k in 1..tr.len() {
        let (e0, e1) = (tr.error[k - 1], tr.error[k]);
        if e0 * e1 < 0.0 {
            if e1.abs() < band {
                assert_eq!(tr.integrator[k], 0.0, "sample {k}");
                inside += 1;
            } else {
                assert_ne!(tr.integrator[k], 0.0, "sample {k}");
                outside += 1;
            }
        } else {
            assert_ne!(
                tr.integrator[k], 0.0,
                "sample {k}: no sign change, no reset"
            );
        }
    }
    assert!(
        inside >= 3 && outside > 0,
        "{inside} resets, {outside} crossings outside"
    );
}

#[test]
fn variable_gain_integrates_at_gain_ki_inside_the_band_and_ki_outside() {
    let stage = quiet(Some(Friction::Dahl(Dahl::new(8.66e6, 0.64, 1.0).unwrap())));
    let (band, gain) = (50e-9, 4.0);
    let pid = factory();
    let c = Controller::VariableGainIntegral(VariableGainIntegral { pid, band, gain });
    let tr = run(&stage, c, 1e-3, 0.3);
    let t = stage.period();
    let (mut inside, mut outside) = (0, 0);
    for k in 1..tr.len() {
        let e = tr.error[k];
        let limit = stage.amplifier.force_limit();
        if tr.integrator[k].abs() >= limit {
            continue; // clamped
        }
        let step = tr.integrator[k] - tr.integrator[k - 1];
        let want = if e.abs() < band {
            inside += 1;
            pid.ki * t * gain * e
        } else {
            outside += 1;
            pid.ki * t * e
        };
        assert!(
            (step - want).abs() <= 1e-12 * (1.0 + tr.integrator[k].abs()),
            "{k}"
        );
    }
    assert!(inside > 100 && outside > 100);
}

#[test]
fn disturbance_observer_removes_a_bias_with_qs_time_constant() {
    // Friction-free, ki = 0: the PID alone leaves e = bias / kp; the observer removes it.
    let bias = 0.2;
    let stage = Stage {
        bias_force: bias,
        ..quiet(None)
    };
    let pid = Pid {
        ki: 0.0,
        ..factory()
    };
    let hold = Reference {
        position: vec![0.0; 8000],
        velocity: vec![0.0; 8000],
        acceleration: vec![0.0; 8000],
        ..Reference::default()
    };
    let plain = simulate(&stage, &Controller::Pid(pid), &hold, 0, &Start::default()).unwrap();
    let offset = *plain.error.last().unwrap();
    assert!(
        (offset + bias / pid.kp).abs() < 1e-3 * bias / pid.kp,
        "{offset}"
    );
    let f = 20.0;
    let dob = Controller::DisturbanceObserver(DisturbanceObserver::strict(pid, stage.mass, f));
    let tr = simulate(&stage, &dob, &hold, 0, &Start::default()).unwrap();
    assert!(tr.error.last().unwrap().abs() < 1e-6 * offset.abs());
    // The estimate (the model channel) is Q's step response to the bias: the bracket
    // m·a − u_applied is exactly the bias from sample 2 on; Q's recursion, run here on that
    // step, predicts it.
    let a = (-2.0 * std::f64::consts::PI * f * stage.period()).exp();
    let (mut q1, mut q2, mut input) = (0.0, 0.0, 0.0);
    let mut predicted = vec![0.0; tr.len()];
    for (k, p) in predicted.iter_mut().enumerate() {
        q2 = a * q2 + (1.0 - a) * q1;
        q1 = a * q1 + (1.0 - a) * input;
        if k >= 2 {
            input = bias;
        }
        *p = q2;
    }
    let mut checked = 0;
    for (k, (&want, &got)) in predicted.iter().zip(&tr.friction_model).enumerate() {
        if want > 0.01 * bias {
            assert!((got - want).abs() <= 0.05 * want, "{k}: {got} vs {want}");
            checked += 1;
        }
    }
    assert!(checked > 1000);
    // Q's time constant: two first-order stages of 1/(2π f) each, 63 % after about 2.15 τ.
    let tau = 1.0 / (2.0 * std::f64::consts::PI * f);
    let k63 = tr
        .friction_model
        .iter()
        .position(|d| *d >= 0.632 * bias)
        .unwrap();
    let t63 = k63 as f64 * stage.period();
    assert!(
        (t63 / tau - 2.146).abs() < 0.05 * 2.146,
        "{t63} s for τ = {tau} s"
    );
    // Small bandwidth: the observer does nothing, the base PID's offset remains.
    let slow = Controller::DisturbanceObserver(DisturbanceObserver::strict(pid, stage.mass, 1e-6));
    let tr = simulate(&stage, &slow, &hold, 0, &Start::default()).unwrap();
    assert!((tr.error.last().unwrap() - offset).abs() < 1e-6 * offset.abs());
}

/// Settling times \[s\] of a trace's error after `move_end`, at 3, 10 and 100 nm.
fn settling(tr: &Trace, period: f64) -> Vec<f64> {
    let m = niasa_core::StepMetrics::of(
        |k| tr.t[k],
        &tr.error,
        period,
        tr.move_end,
        1.0,
        &[3e-9, 10e-9, 100e-9],
        &niasa_core::MetricSettings {
            in_position_tol: 3e-9,
            in_position_window: 0.01,
        },
    );
    m.settling
}

#[test]
/// Fails if `Drive::Reference` advances the model by anything but the reference's increment
/// (e.g. `-10 * (r[k] - r[k-1])`, which leaves the settling times finite), or if the measured
/// drive's exact model does not restore the friction-free settling.
fn friction_feedforward_with_the_plants_own_model_restores_the_linear_loop() {
    // Noise-free, no quantisation: the measured position is the true motion, and the exact
    // model driven by it cancels the friction one sample late.
    let dahl = Dahl::new(8.66e6, 0.64, 1.0).unwrap();
    let with = quiet(Some(Friction::Dahl(dahl)));
    let without = quiet(None);
    let pid = factory();
    let t = with.period();
    let linear = settling(&run(&without, Controller::Pid(pid), 1e-3, 0.4), t);
    let ff = |drive| {
        Controller::FrictionFeedforward(FrictionFeedforward {
            pid,
            model: Friction::Dahl(dahl),
            drive,
        })
    };
    let exact = settling(&run(&with, ff(Drive::Measured), 1e-3, 0.4), t);
    for (a, b) in exact.iter().zip(&linear) {
        assert!(
            (a - b).abs() <= 0.01 * b,
            "{exact:?} vs friction-free {linear:?}"
        );
    }
    let plain = settling(&run(&with, Controller::Pid(pid), 1e-3, 0.4), t);
    assert!(
        plain[0] > 1.1 * linear[0],
        "friction matters: {plain:?} vs {linear:?}"
    );
    // Driven by the quantised measurement (61 pm counts), the model sees a staircase.
    let quantised = Stage {
        encoder: Stage::als130h().encoder,
        ..with
    };
    let counts = settling(&run(&quantised, ff(Drive::Measured), 1e-3, 0.4), t);
    assert!(counts.iter().all(|s| s.is_finite()));
    // 61 pm quantisation moves the settling times by 0.2 % here (stated in the docs).
    for (a, b) in counts.iter().zip(&exact) {
        assert!((a - b).abs() <= 0.02 * b, "{counts:?} vs {exact:?}");
    }
    // Driven by the reference, the model is the Dahl law along the reference's increments
    // (none at the first sample), written out here in closed form for shape 1:
    // F[k] = s fc - (s fc - F[k-1]) exp(-sigma |dx| / fc), s = sign(dx).
    let tr = run(&with, ff(Drive::Reference), 1e-3, 0.4);
    let mut f = 0.0;
    for k in 0..tr.len() {
        let dx = if k == 0 {
            0.0
        } else {
            tr.reference[k] - tr.reference[k - 1]
        };
        if dx != 0.0 {
            let s = dx.signum() * dahl.fc;
            f = s - (s - f) * (-dahl.sigma * dx.abs() / dahl.fc).exp();
        }
        assert!(
            (tr.friction_model[k] - f).abs() <= 1e-9 * dahl.fc,
            "sample {k}: model {} vs Dahl along the reference {f}",
            tr.friction_model[k]
        );
    }
    // It compensates the friction of the motion the stage lags: during the move the error is
    // smaller than the plain PID's (the model pushes with +fc, the friction brakes with it).
    let base = run(&with, Controller::Pid(pid), 1e-3, 0.4);
    let end = (tr.move_end * with.sample_rate) as usize;
    let rms = |e: &[f64]| (e.iter().map(|v| v * v).sum::<f64>() / e.len() as f64).sqrt();
    let (ours, theirs) = (rms(&tr.error[..end]), rms(&base.error[..end]));
    assert!(ours < 0.95 * theirs, "{ours} vs the PID's {theirs}");
    // After a monotone move the model holds +fc: the loop is the PID's plus a constant force
    // (which the integrator no longer has to supply), so the settling times are the PID's.
    let by_reference = settling(&tr, t);
    for (a, b) in by_reference.iter().zip(&plain) {
        assert!(
            a.is_finite() && (a - b).abs() <= 2.0 * t,
            "{by_reference:?} vs {plain:?}"
        );
    }
}

#[test]
fn dither_is_on_after_the_move_and_off_once_in_position() {
    let stage = Stage::als130h();
    let (amp, f) = (0.05, 1000.0);
    let c = Controller::Dither(Dither {
        pid: factory(),
        amplitude: amp,
        frequency_hz: f,
        off_band: 10e-9,
        off_hold: 10e-3,
        fade: 0.0,
    });
    let base = run(&stage, Controller::Pid(factory()), 1e-3, 1.0);
    let tr = run(&stage, c, 1e-3, 1.0);
    let diff: Vec<f64> = tr
        .control
        .iter()
        .zip(&base.control)
        .map(|(a, b)| a - b)
        .collect();
    let fs = stage.sample_rate;
    let end = (PointToPoint::new(1e-3, 1.0, None, None).unwrap().duration() * fs).ceil() as usize;
    assert!(
        diff[..end].iter().all(|d| *d == 0.0),
        "no dither during the move"
    );
    // The dither line at the set amplitude just after the move: the command's component at
    // the dither frequency, relative to the base PID's command on the same step (projected on
    // the dither's sine and cosine over whole periods).
    let line = |from: usize, n: usize| -> f64 {
        let (mut s, mut c) = (0.0, 0.0);
        for (k, d) in diff.iter().enumerate().skip(from).take(n) {
            let w = 2.0 * std::f64::consts::PI * f * k as f64 / fs;
            s += d * w.sin();
            c += d * w.cos();
        }
        2.0 * (s * s + c * c).sqrt() / n as f64
    };
    let period = (fs / f).round() as usize * 8;
    assert!(
        (line(end + 2, period) - amp).abs() < 0.1 * amp,
        "{}",
        line(end + 2, period)
    );
    // After the off rule fired, no dither line is left in the command.
    assert!(
        line(tr.len() - period, period) < 0.02 * amp,
        "{}",
        line(tr.len() - period, period)
    );
}
