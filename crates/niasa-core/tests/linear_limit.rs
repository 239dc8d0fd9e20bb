//! The friction-free loop of `simulate` equals the nalgebra state-space system of `linear`.

use niasa_core::linear::ClosedLoop;
use niasa_core::{simulate, Controller, Pid, PointToPoint, Reference, Stage, Start};

#[test]
fn friction_free_simulation_equals_state_space() {
    let stage = Stage {
        friction: None,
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
    };
    let controller = Controller::pid(pid);
    let m = PointToPoint::new(2e-3, 5.0, Some(0.05), Some(2e3)).unwrap();
    let n = 1600;
    let r = Reference::sample(|t| m.sample(t), 1e-3, n, stage.sample_rate, m.duration()).unwrap();
    let tr = simulate(&stage, &controller, &r, 0, &Start::default()).unwrap();
    let sys = ClosedLoop::new(&stage, &controller);
    assert!(sys.spectral_radius() < 1.0);
    let inputs: Vec<[f64; 4]> = (0..n)
        .map(|k| {
            [
                r.position[k],
                r.velocity[k],
                r.acceleration[k],
                stage.bias_force,
            ]
        })
        .collect();
    let expected = sys.response(r.position[0], &inputs);
    let scale = expected.iter().fold(0.0f64, |a, &b| a.max(b.abs()));
    for (k, (a, b)) in tr.position.iter().zip(&expected).enumerate() {
        assert!((a - b).abs() <= 1e-9 * scale, "sample {k}: {a} vs {b}");
    }
}
