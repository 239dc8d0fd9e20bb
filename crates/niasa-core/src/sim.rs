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

use crate::amplifier::Amplifier;
use crate::controller::{Controller, ControllerState};
use crate::encoder::Quantiser;
use crate::error::{finite, NiasaError, Result};
use crate::friction::Dahl;
use crate::plant::{Plant, PlantState, NO_FRICTION};
use crate::profile::Reference;
use crate::stage::Stage;
use crate::trace::{Recorder, Trace};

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

/// Checks that a reference's channels (and its injection, if any) agree in length and are usable.
fn check_reference(reference: &Reference) -> Result<()> {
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
    Ok(())
}

/// Checks that the start and every reference position lie on the stage's travel,
/// `[-travel/2, travel/2]` (a position off it would only diverge at the first sample).
fn check_travel(stage: &Stage, reference: &Reference, start: &Start) -> Result<()> {
    let half = 0.5 * stage.travel;
    if let Some(p) = start.position {
        if p.is_finite() && p.abs() > half {
            return Err(NiasaError::InvalidParameter {
                name: "start.position",
                value: p,
                unit: "m",
                reason: "must lie on the stage's travel, within travel/2 of 0",
            });
        }
    }
    if let Some(k) = reference.position.iter().position(|p| p.abs() > half) {
        return Err(NiasaError::Inconsistent {
            name: "reference",
            reason: format!(
                "reference[{k}] = {} m is off the stage's travel [-{half}, {half}] m",
                reference.position[k]
            ),
        });
    }
    Ok(())
}

/// Loops whose plant substeps [`ServoLoop::run_lockstep`] interleaves.
pub(crate) const LANES: usize = 4;

/// The running servo loop: plant, controller, delay line and noise generator, advanced sample by
/// sample along successive references. The sample count (and so the time) runs on across
/// references, which is how a chain of steps carries its state from one step to the next.
pub(crate) struct ServoLoop {
    plant: Plant,
    amp: Amplifier,
    inv_kf: f64,
    quantiser: Quantiser,
    rng: Xoshiro256PlusPlus,
    sensor_noise: f64,
    force_noise: f64,
    limit: f64,
    period: f64,
    has_friction: bool,
    ps: PlantState,
    cs: ControllerState,
    pending: Vec<f64>,
    slot: usize,
    /// Samples simulated so far.
    k: usize,
}

impl ServoLoop {
    /// A loop at `start`, about to follow a reference whose first position is `r0` [m].
    pub(crate) fn new(
        stage: &Stage,
        controller: &Controller,
        r0: f64,
        seed: u64,
        start: &Start,
    ) -> Result<Self> {
        stage.validate()?;
        controller.validate()?;
        let x0 = match start.position {
            Some(p) => finite("start.position", p, "m")?,
            None => r0,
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
        let amp = stage.amplifier;
        let quantiser = stage.encoder.quantiser();
        let ps = PlantState {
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
        let cs = ControllerState::new(
            controller,
            period,
            amp.force_limit(),
            first_measure,
            r0 - first_measure,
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
        Ok(Self {
            plant: Plant::new(stage),
            amp,
            inv_kf: 1.0 / amp.force_constant,
            quantiser,
            rng: Xoshiro256PlusPlus::seed_from_u64(seed),
            sensor_noise: stage.sensor_noise,
            force_noise: stage.force_noise,
            limit: 10.0 * stage.travel,
            period,
            has_friction: stage.friction.is_some(),
            pending: vec![cs.integral; stage.delay_samples],
            slot: 0,
            ps,
            cs,
            k: 0,
        })
    }

    /// Replaces the true friction's parameters (e.g. a new draw for the next step), keeping its
    /// force (clipped to the new ±fc) and its remembered direction. No-op on a friction-free
    /// stage.
    pub(crate) fn set_friction(&mut self, dahl: Dahl) {
        if self.has_friction {
            self.plant.set_friction(&mut self.ps, dahl);
        }
    }

    /// Runs every sample of `reference` (already checked), recording into `rec`.
    pub(crate) fn run<R: Recorder>(&mut self, reference: &Reference, rec: &mut R) -> Result<()> {
        for j in 0..reference.position.len() {
            self.sample(reference, j, rec)?;
        }
        Ok(())
    }

    /// Runs `loops` side by side, sample by sample, each along its own reference (all of the
    /// same length) into its own recorder. Every loop does exactly the arithmetic it would do
    /// alone — results are bit for bit those of [`ServoLoop::run`] — but the plant substeps of
    /// groups of [`LANES`] loops are interleaved ([`Plant::advance_lanes`]) so that their
    /// independent dependency chains (one `exp` per substep) overlap in the processor.
    pub(crate) fn run_lockstep<R: Recorder>(
        loops: &mut [ServoLoop],
        references: &[&Reference],
        recs: &mut [R],
    ) -> Result<()> {
        let n = references.first().map_or(0, |r| r.position.len());
        debug_assert!(references.iter().all(|r| r.position.len() == n));
        let m = loops.len();
        let mut drive = vec![(0.0, 0.0, 0.0); m];
        for j in 0..n {
            for l in 0..m {
                drive[l] = loops[l].control(references[l], j, &mut recs[l]);
            }
            let mut lo = 0;
            for group in loops.chunks_mut(LANES) {
                if let Ok(g) = <&mut [ServoLoop; LANES]>::try_from(&mut *group) {
                    let plant = g[0].plant;
                    let [a, b, c, d] = g;
                    let dr = &drive[lo..lo + LANES];
                    plant.advance_lanes(
                        [&mut a.ps, &mut b.ps, &mut c.ps, &mut d.ps],
                        [dr[0].0, dr[1].0, dr[2].0, dr[3].0],
                        [dr[0].1, dr[1].1, dr[2].1, dr[3].1],
                    );
                } else {
                    for (l, servo) in group.iter_mut().enumerate() {
                        let (i_cmd, noise_f, _) = drive[lo + l];
                        servo.plant.advance(&mut servo.ps, i_cmd, noise_f);
                    }
                }
                lo += group.len();
            }
            for l in 0..m {
                loops[l].finish_sample(drive[l].2)?;
            }
        }
        Ok(())
    }

    /// Sample `j` of `reference`.
    #[inline(always)]
    fn sample<R: Recorder>(&mut self, reference: &Reference, j: usize, rec: &mut R) -> Result<()> {
        let (i_cmd, noise_f, u) = self.control(reference, j, rec);
        self.plant.advance(&mut self.ps, i_cmd, noise_f);
        self.finish_sample(u)
    }

    /// The first part of sample `j`: noise, measurement, controller, delay line, amplifier,
    /// record. Returns the current command [A], the force disturbance [N] and the controller
    /// output [N] for the plant step that follows.
    #[inline(always)]
    fn control<R: Recorder>(
        &mut self,
        reference: &Reference,
        j: usize,
        rec: &mut R,
    ) -> (f64, f64, f64) {
        let (sn, fnz) = (self.sensor_noise, self.force_noise);
        let delay = self.pending.len();
        let noise_x = if sn > 0.0 {
            sn * normal(&mut self.rng)
        } else {
            0.0
        };
        let noise_f = if fnz > 0.0 {
            fnz * normal(&mut self.rng)
        } else {
            0.0
        };
        let measured = self.quantiser.measure(self.ps.x + noise_x);
        let (r, vr, ar) = (
            reference.position[j],
            reference.velocity[j],
            reference.acceleration[j],
        );
        let u = self.cs.step(r, vr, ar, measured);
        let out = match reference.injection.get(j) {
            Some(d) => u + d,
            None => u,
        };
        let applied = if delay == 0 {
            out
        } else {
            let a = self.pending[self.slot];
            self.pending[self.slot] = out;
            self.slot += 1;
            if self.slot == delay {
                self.slot = 0;
            }
            a
        };
        let i_cmd = self.amp.current_command(applied, self.inv_kf);
        self.plant.start_period(&mut self.ps, i_cmd);
        rec.record(
            self.k as f64 * self.period,
            r,
            &self.ps,
            measured,
            u,
            self.cs.model_force(),
            self.cs.integral,
        );
        (i_cmd, noise_f, u)
    }

    /// The end of a sample, after the plant step: the clock, and the divergence check on the
    /// new state and the controller output `u` [N].
    #[inline(always)]
    fn finish_sample(&mut self, u: f64) -> Result<()> {
        self.k += 1;
        let ps = &self.ps;
        if !(ps.x.abs() <= self.limit && ps.v.is_finite() && u.is_finite()) {
            return Err(NiasaError::Diverged {
                time: self.k as f64 * self.period,
                sample: self.k,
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
        Ok(())
    }
}

/// Simulates `reference.position.len()` control samples of `stage` under `controller`.
pub fn simulate(
    stage: &Stage,
    controller: &Controller,
    reference: &Reference,
    seed: u64,
    start: &Start,
) -> Result<Trace> {
    check_reference(reference)?;
    stage.validate()?;
    check_travel(stage, reference, start)?;
    let r0 = match (start.position, reference.position.first()) {
        (_, Some(&r)) => r,
        (Some(p), None) => p,
        (None, None) => 0.0,
    };
    let mut servo = ServoLoop::new(stage, controller, r0, seed, start)?;
    let mut trace = Trace::with_capacity(reference.position.len(), reference.move_end)?;
    servo.run(reference, &mut trace)?;
    Ok(trace)
}
