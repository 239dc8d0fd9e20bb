//! In the linear limit (no friction, noise, quantisation, viscous term, current loop or
//! saturation) the simulated loop, and the discrete state-space model of [`niasa_core::linear`],
//! both equal the loop written out here from first principles — the zero-order hold of the
//! double integrator in closed form, the PID's difference equations, the delay line — under both
//! feedforward timing rules. Nothing of the package's own loop arithmetic is reused: a bug
//! shared by the simulator and `linear.rs` (e.g. in a common helper) fails here.

use niasa_core::linear::ClosedLoop;
use niasa_core::{
    simulate, Controller, FeedforwardTiming, Pid, PointToPoint, Reference, Stage, Start,
};

fn check(timing: FeedforwardTiming) {
    let stage = Stage {
        friction: None,
        viscous: 0.0,
        sensor_noise: 0.0,
        force_noise: 0.0,
        encoder_resolution: 0.0,
        bias_force: 0.02,
        delay_samples: 2,
        ..Stage::als130h()
    };
    let pid = Pid {
        kp: 4.183e5,
        ki: 4.183e7,
        kd: 894.0,
        derivative_cutoff: Some(500.0),
        kvff: 3.0,
        kaff: 1.8,
        ksff: 0.0,
        feedforward_timing: timing,
    };
    let controller = Controller::pid(pid);
    let m = PointToPoint::new(2e-3, 5.0, Some(0.05), Some(2e3)).unwrap();
    let n = 1600;
    let r = Reference::sample(|t| m.sample(t), 1e-3, n, stage.sample_rate, m.duration()).unwrap();
    let tr = simulate(&stage, &controller, &r, 0, &Start::default()).unwrap();
    let sys = ClosedLoop::new(&stage, &controller);
    assert!(sys.spectral_radius() < 1.0);
    // The feedforward inputs by the timing rule, written out here independently of the loop.
    let (d, t) = (stage.delay_samples, stage.period());
    let at = |k: usize| (r.position[k.min(n - 1)], r.velocity[k.min(n - 1)]);
    let interval = |k: usize| {
        let ((r0, v0), (r1, v1)) = (at(k), at(k + 1));
        ((r1 - r0) / t, (v1 - v0) / t)
    };
    let ff = |k: usize| match timing {
        FeedforwardTiming::Interval => interval(k + d),
        FeedforwardTiming::Sampled => (r.velocity[k], r.acceleration[k]),
    };
    let held: Vec<f64> = match timing {
        FeedforwardTiming::Interval => (0..d)
            .map(|i| {
                let (v, a) = interval(i);
                pid.kvff * v + pid.kaff * a
            })
            .collect(),
        FeedforwardTiming::Sampled => vec![],
    };
    let inputs: Vec<[f64; 4]> = (0..n)
        .map(|k| {
            let (v, a) = ff(k);
            [r.position[k], v, a, stage.bias_force]
        })
        .collect();
    let model = sys.response(r.position[0], &held, &inputs);
    // The loop from first principles: x+ = x + T v + T²/(2m) F, v+ = v + T F / m with
    // F = u[k - d] + bias (the first d samples apply the held feedforward);
    // I[k] = I[k-1] + kI T e[k], D[k] = α D[k-1] + kD (1 - α)/T (e[k] - e[k-1]),
    // u[k] = kP e[k] + I[k] + D[k] + kvff v_ff[k] + kaff a_ff[k], α = exp(-2π f_D T).
    let alpha = (-2.0 * std::f64::consts::PI * 500.0 * t).exp();
    let g = pid.kd * (1.0 - alpha) / t;
    let (mut x, mut v, mut i, mut dd) = (r.position[0], 0.0, 0.0, 0.0);
    let mut e_prev = r.position[0] - x;
    // The delay line starts holding the first intervals' feedforward (interval rule) or zeros.
    let mut line: std::collections::VecDeque<f64> = (0..d)
        .map(|j| held.get(j).copied().unwrap_or(0.0))
        .collect();
    let mut expected = Vec::with_capacity(n);
    for input in &inputs {
        expected.push(x);
        let e = input[0] - x;
        i += pid.ki * t * e;
        dd = alpha * dd + g * (e - e_prev);
        e_prev = e;
        let u = pid.kp * e + i + dd + pid.kvff * input[1] + pid.kaff * input[2];
        line.push_back(u);
        let f = line.pop_front().unwrap() + stage.bias_force;
        x += t * v + 0.5 * t * t * f / stage.mass;
        v += t * f / stage.mass;
    }
    let scale = expected.iter().fold(0.0f64, |a, &b| a.max(b.abs()));
    for (k, ((a, b), c)) in tr.position.iter().zip(&expected).zip(&model).enumerate() {
        assert!(
            (a - b).abs() <= 1e-9 * scale,
            "sample {k}: simulated {a} vs {b}"
        );
        assert!(
            (c - b).abs() <= 1e-9 * scale,
            "sample {k}: linear.rs {c} vs {b}"
        );
    }
}

#[test]
fn linear_limit_matches_state_space_with_interval_feedforward() {
    check(FeedforwardTiming::Interval);
}

#[test]
fn linear_limit_matches_state_space_with_sampled_feedforward() {
    check(FeedforwardTiming::Sampled);
}
