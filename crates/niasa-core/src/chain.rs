//! A chain of point-to-point steps on one stage, the unit of a Monte-Carlo campaign.
//!
//! The steps run back to back in one servo loop, as on a real stage: position, velocity,
//! friction state, controller integral, NIASA model and delay line all carry from one step to
//! the next, and the sample clock runs on. Each step moves from the previous target to its own
//! with the same rest-to-rest profile (direction from the sign of the displacement), then holds
//! for the record time; before it starts, the true friction takes the step's parameters (force
//! and direction kept, see [`crate::friction::DahlState::reparametrised`]). Only the position
//! error is recorded, and each step is reduced to its [`StepMetrics`] at once.
//!
//! The noise stream is seeded once per chain, so every controller run on the same chain with the
//! same seed sees the same noise and the same friction: comparisons are paired.

use crate::controller::Controller;
use crate::error::{finite, positive, NiasaError, Result};
use crate::friction::Dahl;
use crate::metrics::{MetricSettings, StepMetrics};
use crate::profile::{PointToPoint, Reference};
use crate::sim::{ServoLoop, Start};
use crate::stage::Stage;
use crate::trace::ErrorRecord;

/// The move every step of a chain makes (SI units).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct StepMove {
    /// Acceleration limit [m/s²].
    pub accel: f64,
    /// Velocity limit [m/s].
    pub vmax: Option<f64>,
    /// Jerk limit [m/s³].
    pub jerk: Option<f64>,
    /// Record after the move ends [s].
    pub record: f64,
}

/// One step: where it goes and the true friction while it runs.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ChainStep {
    /// Target position [m].
    pub target: f64,
    /// True friction during the step (the stage's shape factor is kept).
    pub sigma: f64,
    /// Coulomb level during the step [N].
    pub fc: f64,
    /// Whether the step's metrics are kept (a warm-up step's are not).
    pub recorded: bool,
}

/// A chain: where it starts, its steps, their move, and what is measured.
#[derive(Debug, Clone, PartialEq)]
pub struct Chain {
    /// Start position, at rest [m].
    pub start: f64,
    /// The steps, in order.
    pub steps: Vec<ChainStep>,
    /// The move of every step.
    pub step_move: StepMove,
    /// Settling tolerances [m].
    pub tolerances: Vec<f64>,
    /// In-position window settings.
    pub metrics: MetricSettings,
}

/// Runs `chain` under `controller` with noise seed `seed` and returns the metrics of each
/// recorded step, in order.
pub fn run_chain(
    stage: &Stage,
    controller: &Controller,
    chain: &Chain,
    seed: u64,
) -> Result<Vec<StepMetrics>> {
    let Chain {
        start,
        ref steps,
        ref step_move,
        ref tolerances,
        metrics: ref settings,
    } = *chain;
    finite("start", start, "m")?;
    positive("accel", step_move.accel, "m/s^2")?;
    positive("record", step_move.record, "s")?;
    positive("in_position_tol", settings.in_position_tol, "m")?;
    positive("in_position_window", settings.in_position_window, "s")?;
    if tolerances.is_empty() {
        return Err(NiasaError::Inconsistent {
            name: "tolerances",
            reason: "at least one tolerance [m] is needed".into(),
        });
    }
    for &tol in tolerances {
        positive("tolerances", tol, "m")?;
    }
    let shape = stage.friction.map_or(1.0, |d| d.shape);
    let params: Vec<Dahl> = steps
        .iter()
        .enumerate()
        .map(|(j, s)| {
            finite("target", s.target, "m")?;
            Dahl::new(s.sigma, s.fc, shape).map_err(|e| NiasaError::Inconsistent {
                name: "friction",
                reason: format!("step {j}: {e}"),
            })
        })
        .collect::<Result<_>>()?;
    let fs = stage.sample_rate;
    let period = stage.period();
    let mut servo = ServoLoop::new(
        stage,
        controller,
        start,
        seed,
        &Start {
            position: Some(start),
            ..Start::default()
        },
    )?;
    let mut from = start;
    let mut out = Vec::with_capacity(steps.len());
    let mut record = ErrorRecord::default();
    for (step, dahl) in steps.iter().zip(params) {
        let distance = step.target - from;
        let (reference, direction) = if distance == 0.0 {
            let n = (step_move.record * fs).round() as usize;
            (hold(from, n), 0.0)
        } else {
            let p = PointToPoint::new(distance, step_move.accel, step_move.vmax, step_move.jerk)?;
            let n = ((p.duration() + step_move.record) * fs).round() as usize;
            let r = Reference::sample(|t| p.sample(t), from, n, fs, p.duration());
            (r, distance.signum())
        };
        servo.set_friction(dahl);
        record.0.clear();
        servo.run(&reference, &mut record)?;
        if step.recorded {
            out.push(StepMetrics::of(
                |k| k as f64 * period,
                &record.0,
                period,
                reference.move_end,
                direction,
                tolerances,
                settings,
            ));
        }
        from = step.target;
    }
    Ok(out)
}

/// A reference holding `position` [m] for `n` samples.
fn hold(position: f64, n: usize) -> Reference {
    Reference {
        position: vec![position; n],
        velocity: vec![0.0; n],
        acceleration: vec![0.0; n],
        move_end: 0.0,
        injection: Vec::new(),
    }
}
