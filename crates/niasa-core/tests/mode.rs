//! The structural mode: the simulated two-mass plant against the independent state-space loop
//! of [`niasa_core::linear`] (one exponential per period, against the plant's per-substep
//! flows), the rigid limit of a stiff mode, and the rigid stage left bit for bit alone.

use niasa_core::linear::{loop_response, ClosedLoop};
use niasa_core::{simulate, Controller, Mode, Pid, PointToPoint, Reference, Stage, Start, Trace};

fn quiet(mode: Option<Mode>) -> Stage {
    Stage {
        friction: None,
        sensor_noise: 0.0,
        force_noise: 0.0,
        encoder_resolution: 0.0,
        bias_force: 0.02,
        viscous: 3.0,
        mode,
        ..Stage::als130h()
    }
}

fn pid() -> Pid {
    Pid {
        kp: 1.5e5,
        ki: 1.0e7,
        kd: 400.0,
        derivative_cutoff: Some(800.0),
        kvff: 0.0,
        kaff: 1.8,
        ksff: 0.0,
        feedforward_timing: niasa_core::FeedforwardTiming::Sampled,
    }
}

fn run(stage: &Stage) -> (Trace, Reference) {
    let m = PointToPoint::new(1e-3, 2.0, Some(0.05), None).unwrap();
    let n = 1600;
    let r = Reference::sample(|t| m.sample(t), 1e-3, n, stage.sample_rate, m.duration()).unwrap();
    let tr = simulate(stage, &Controller::pid(pid()), &r, 0, &Start::default()).unwrap();
    (tr, r)
}

/// Fails if the plant's per-substep flow, its motor/load assignment of the forces, or the
/// linear loop's flexible discretisation is wrong (they are built independently).
#[test]
fn friction_free_flexible_stage_equals_the_state_space_loop() {
    let mode = Stage::als130h_flexible().mode.unwrap();
    let stage = quiet(Some(mode));
    let (tr, r) = run(&stage);
    let controller = Controller::pid(pid());
    let sys = ClosedLoop::new(&stage, &controller);
    assert!(sys.spectral_radius() < 1.0);
    let inputs: Vec<[f64; 4]> = (0..r.position.len())
        .map(|k| {
            [
                r.position[k],
                r.velocity[k],
                r.acceleration[k],
                stage.bias_force,
            ]
        })
        .collect();
    let expected = sys.response(r.position[0], &[], &inputs);
    for (k, (a, b)) in tr.position.iter().zip(&expected).enumerate() {
        assert!((a - b).abs() <= 1e-12, "sample {k}: {a} vs {b}");
    }
    // The mode rings: the flexible response differs from the rigid one by far more.
    let (rigid, _) = run(&quiet(None));
    let gap = rigid
        .position
        .iter()
        .zip(&tr.position)
        .map(|(a, b)| (a - b).abs())
        .fold(0.0, f64::max);
    assert!(gap > 1e-9, "{gap}");
}

/// Fails if a stiff mode does not reduce to the rigid stage (wrong mass split or coupling).
#[test]
fn a_stiff_mode_is_the_rigid_stage() {
    let stiff = Mode {
        frequency_hz: 2e5,
        damping: 0.7,
        mass_ratio: 0.5,
    };
    // No viscous term: the rigid plant is then exact too (its Verlet viscous term is not).
    let (a, _) = run(&Stage {
        viscous: 0.0,
        ..quiet(Some(stiff))
    });
    let (b, _) = run(&Stage {
        viscous: 0.0,
        ..quiet(None)
    });
    let worst = a
        .position
        .iter()
        .zip(&b.position)
        .map(|(x, y)| (x - y).abs())
        .fold(0.0, f64::max);
    assert!(worst < 2e-11, "{worst}");
}

/// Fails if the loop transmission misses the resonance: near 1.2 kHz the flexible plant's
/// gain rises far above the rigid plant's.
#[test]
fn the_loop_transmission_shows_the_resonance() {
    let c = Controller::pid(pid());
    let f = [300.0, 1200.0];
    let flex = loop_response(&quiet(Stage::als130h_flexible().mode), &c, &f).unwrap();
    let rigid = loop_response(&quiet(None), &c, &f).unwrap();
    assert!((flex[0].norm() / rigid[0].norm() - 1.0).abs() < 0.2);
    assert!(flex[1].norm() > 5.0 * rigid[1].norm());
}
