//! In the linear limit (no friction, noise, quantisation, viscous term, current loop or
//! saturation) the simulated loop equals the discrete state-space model of [`niasa_core::linear`]
//! (an independent construction), under both feedforward timing rules.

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
        encoder: niasa_core::encoder::Encoder { resolution: 0.0 },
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
    let expected = sys.response(r.position[0], &held, &inputs);
    let scale = expected.iter().fold(0.0f64, |a, &b| a.max(b.abs()));
    for (k, (a, b)) in tr.position.iter().zip(&expected).enumerate() {
        assert!((a - b).abs() <= 1e-9 * scale, "sample {k}: {a} vs {b}");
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
