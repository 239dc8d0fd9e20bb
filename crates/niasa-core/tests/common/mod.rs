//! Fixtures shared by the integration tests and the `digests` example (included as a module:
//! `mod common;`, or `#[path]` from the example).

#![allow(dead_code)]

use niasa_core::{Friction, Pid, Stage};

/// The first experiment's factory PID on the default stage, rounded (crossover near 100 Hz,
/// 35° phase margin: `niasa.tunings.factory`): kP \[N/m\], kI \[N/(m·s)\], kD \[N·s/m\], a
/// 500 Hz derivative filter, no feedforward.
pub fn factory() -> Pid {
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

/// The default stage with `friction`, without noise and without quantisation.
pub fn quiet(friction: Option<Friction>) -> Stage {
    Stage {
        friction,
        sensor_noise: 0.0,
        force_noise: 0.0,
        encoder_resolution: 0.0,
        ..Stage::als130h()
    }
}
