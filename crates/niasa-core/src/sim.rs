//! The servo loop at the stage's sample rate.
//!
//! At each sample k (time t = k·T): the encoder measures `x(kT)` plus sensor noise and
//! quantises it; the controller computes its force command from the reference and the
//! measurement; the command computed `delay_samples` samples earlier is converted to a saturated
//! current by the amplifier; the mechanics advance over `[kT, (k+1)T)` under that current and a
//! force disturbance that is constant over the period. Noise comes from one seeded
//! `Xoshiro256PlusPlus` stream, drawn in a fixed order (sensor, then force, each when its level is
//! non-zero), so the same seed gives the same noise whatever the controller: comparisons are
//! paired.

use rand::SeedableRng;
use rand_distr::{Distribution, StandardNormal};
use rand_xoshiro::Xoshiro256PlusPlus;

use crate::controller::{Controller, ControllerState};
use crate::error::{finite, NiasaError, Result};
use crate::plant::{Plant, PlantState, NO_FRICTION};
use crate::profile::Reference;
use crate::stage::Stage;
use crate::trace::Trace;

/// Where a simulation starts (SI units). The default is at rest at position 0 with no force
/// anywhere.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct Start {
    /// Stage position [m]; `None` starts at the reference's first value.
    pub position: Option<f64>,
    /// Stage velocity [m/s].
    pub velocity: f64,
    /// True friction force [N] (|F| ≤ fc).
    pub friction: f64,
    /// NIASA model friction F̂ [N] (|F̂| ≤ fc_hat).
    pub friction_model: f64,
    /// Controller integral term [N]; also the output held during the initial delay.
    pub integrator: f64,
}

/// One standard-normal draw.
#[inline(always)]
fn normal(rng: &mut Xoshiro256PlusPlus) -> f64 {
    StandardNormal.sample(rng)
}

/// Simulates `reference.position.len()` control samples of `stage` under `controller`.
pub fn simulate(
    stage: &Stage,
    controller: &Controller,
    reference: &Reference,
    seed: u64,
    start: &Start,
) -> Result<Trace> {
    stage.validate()?;
    controller.validate()?;
    let n = reference.position.len();
    if reference.velocity.len() != n || reference.acceleration.len() != n {
        return Err(NiasaError::Inconsistent {
            name: "reference",
            reason: "position, velocity and acceleration must have the same length".into(),
        });
    }
    let injection = &reference.injection;
    if !(injection.is_empty() || injection.len() == n) {
        return Err(NiasaError::Inconsistent {
            name: "injection",
            reason: format!(
                "the injection has {} samples but the reference has {n}",
                injection.len()
            ),
        });
    }
    if let Some(k) = injection.iter().position(|f| !f.is_finite()) {
        return Err(NiasaError::Inconsistent {
            name: "injection",
            reason: format!("injection[{k}] = {} N is not finite", injection[k]),
        });
    }
    let x0 = match start.position {
        Some(p) => finite("start.position", p, "m")?,
        None => reference.position.first().copied().unwrap_or(0.0),
    };
    finite("start.velocity", start.velocity, "m/s")?;
    finite("start.integrator", start.integrator, "N")?;
    let friction = stage.friction.unwrap_or(NO_FRICTION);
    let fr0 = if stage.friction.is_some() {
        start.friction
    } else {
        0.0
    };
    let period = stage.period();
    let plant = Plant::new(stage);
    let amp = stage.amplifier;
    let inv_kf = 1.0 / amp.force_constant;
    let quantiser = stage.encoder.quantiser();
    let mut rng = Xoshiro256PlusPlus::seed_from_u64(seed);
    let (sn, fnz) = (stage.sensor_noise, stage.force_noise);
    let limit = 10.0 * stage.travel;

    let mut ps = PlantState {
        x: x0,
        v: start.velocity,
        current: 0.0,
        friction: friction
            .state(fr0)
            .map_err(|_| NiasaError::InvalidParameter {
                name: "start.friction",
                value: fr0,
                unit: "N",
                reason: "initial friction must satisfy |F| <= fc",
            })?,
    };
    let first_measure = quantiser.measure(x0);
    let first_error = reference.position.first().copied().unwrap_or(x0) - first_measure;
    let mut cs = ControllerState::new(
        controller,
        period,
        amp.force_limit(),
        first_measure,
        first_error,
        start.friction_model,
        start.integrator,
    )
    .map_err(|e| match e {
        NiasaError::InvalidParameter {
            name: "f0",
            value,
            unit,
            ..
        } => NiasaError::InvalidParameter {
            name: "start.friction_model",
            value,
            unit,
            reason: "initial model friction must satisfy |F̂| <= fc_hat",
        },
        other => other,
    })?;
    let delay = stage.delay_samples;
    let mut pending = vec![cs.integral; delay];
    let mut slot = 0usize;
    let mut trace = Trace::with_capacity(n, reference.move_end);

    for k in 0..n {
        let noise_x = if sn > 0.0 { sn * normal(&mut rng) } else { 0.0 };
        let noise_f = if fnz > 0.0 {
            fnz * normal(&mut rng)
        } else {
            0.0
        };
        let measured = quantiser.measure(ps.x + noise_x);
        let (r, vr, ar) = (
            reference.position[k],
            reference.velocity[k],
            reference.acceleration[k],
        );
        let u = cs.step(r, vr, ar, measured);
        let out = match injection.get(k) {
            Some(d) => u + d,
            None => u,
        };
        let applied = if delay == 0 {
            out
        } else {
            let a = pending[slot];
            pending[slot] = out;
            slot += 1;
            if slot == delay {
                slot = 0;
            }
            a
        };
        let i_cmd = amp.current_command(applied, inv_kf);
        plant.start_period(&mut ps, i_cmd);
        trace.push(
            k as f64 * period,
            r,
            &ps,
            measured,
            u,
            cs.model_force(),
            cs.integral,
        );
        plant.advance(&mut ps, i_cmd, noise_f);
        if !(ps.x.abs() <= limit && ps.v.is_finite() && u.is_finite()) {
            return Err(NiasaError::Diverged {
                time: (k + 1) as f64 * period,
                sample: k + 1,
                position: ps.x,
                velocity: ps.v,
                control: u,
                reason: if ps.x.is_finite() && ps.v.is_finite() {
                    "position beyond ten travels of the stage"
                } else {
                    "non-finite state"
                },
            });
        }
    }
    Ok(trace)
}
