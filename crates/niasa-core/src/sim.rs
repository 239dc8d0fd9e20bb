//! The servo loop at the stage's sample rate.
//!
//! At each sample k (time t = k·T): the encoder measures `x(kT)` plus sensor noise and
//! quantises it; the controller computes its force command from the reference and the
//! measurement; the command computed `delay_samples` samples earlier is converted to a saturated
//! current by the amplifier; the mechanics advance over `[kT, (k+1)T)` under that current and a
//! force disturbance that is constant over the period.
//!
//! Feedforward timing ([`FeedforwardTiming`](crate::control::FeedforwardTiming)): with `d = delay_samples`, the command computed at
//! sample k acts over `[(k+d)T, (k+d+1)T)`. By default (`Interval`) its feedforward is that of
//! this interval, `kvff (r[k+d+1] - r[k+d])/T + kaff (v_ref[k+d+1] - v_ref[k+d])/T`: the mass
//! times the mean reference acceleration over the interval (a zero-order hold of it moves a rigid
//! mass along the reference's velocity samples exactly) plus the viscous gain times the mean
//! reference velocity, plus `ksff (j_ref[k+d+1] - j_ref[k+d])/T`, the snap feedforward on the
//! interval's mean snap (`ksff = -kaff T²/12` removes the `(T²/12) a` lead the held acceleration
//! leaves in the position where it ramps). The rule runs over the
//! whole reference timeline: the last samples of a reference read its
//! [`Reference::lookahead`] (in a chain, the next step's first samples), and a loop that starts
//! at rest starts with its delay line holding the feedforward of the first d intervals (added to
//! the held integral), as a trajectory generator issues it ahead of the move. `Sampled` uses
//! `kvff v_ref[k] + kaff a_ref[k]` and delays it with the feedback. Noise comes from one seeded
//! xoshiro256++ stream (`crate::noise`: `rand_xoshiro`'s `Xoshiro256PlusPlus`, word for word),
//! drawn in a fixed order (sensor, then force, each when its level is
//! non-zero), so the same seed gives the same noise whatever the controller: comparisons are
//! paired.

#[cfg(target_arch = "x86_64")]
mod lanes;

use crate::amplifier::Amplifier;
use crate::control::{ControlLaw, ControlStart, ControlState, Controller};
use crate::encoder::Quantiser;
use crate::error::{finite, NiasaError, Result};
use crate::friction::{Friction, FrictionModel, FrictionState};
use crate::noise::{normals_four, NoiseRng};
use crate::plant::{Plant, PlantState, NO_FRICTION};
use crate::profile::Reference;
use crate::stage::Stage;
use crate::trace::{Recorder, Sample, Trace};

/// Where a simulation starts (SI units). The default is at rest at position 0 with no force
/// anywhere.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
#[cfg_attr(feature = "serde", derive(serde::Deserialize))]
pub struct Start {
    /// Stage position \[m\]; `None` starts at the reference's first value.
    pub position: Option<f64>,
    /// Stage velocity \[m/s\].
    pub velocity: f64,
    /// True friction force \[N\] (at most the model's force bound, e.g. fc for Dahl).
    pub friction: f64,
    /// NIASA model friction F̂ \[N\] (|F̂| ≤ fc_hat).
    pub friction_model: f64,
    /// Controller integral term \[N\]; also the output held during the initial delay.
    pub integrator: f64,
    /// The precision the controller runs in (not part of the Python `Start`: set by
    /// `simulate(..., controller_precision=...)`).
    #[cfg_attr(feature = "serde", serde(skip))]
    pub controller_precision: crate::control::Precision,
}

/// Checks that a reference's channels (and its injection, if any) agree in length and are
/// usable, and that it carries the jerk a snap feedforward of `ksff` \[N·s⁴/m\] reads.
fn check_reference(reference: &Reference, ksff: f64) -> Result<()> {
    let n = reference.position.len();
    let jerk = reference.jerk.len();
    if reference.velocity.len() != n || reference.acceleration.len() != n || jerk > 0 && jerk != n {
        return Err(NiasaError::Inconsistent {
            name: "reference",
            reason: "position, velocity, acceleration (and jerk, if given) must have the same \
                     length"
                .into(),
        });
    }
    if ksff != 0.0 && jerk == 0 {
        return Err(NiasaError::Inconsistent {
            name: "ksff",
            reason: format!(
                "a snap feedforward of {ksff} N*s^4/m reads the reference's jerk [m/s^3], and \
                 this reference has none (a point-to-point move carries it)"
            ),
        });
    }
    if let Some(k) = reference.jerk.iter().position(|j| !j.is_finite()) {
        return Err(NiasaError::Inconsistent {
            name: "reference",
            reason: format!("jerk[{k}] = {} m/s^3 is not finite", reference.jerk[k]),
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

/// The running servo loop: plant (friction state `S`), controller (state `C`), delay line and
/// noise generator, advanced sample by sample along successive references. The sample count (and
/// so the time) runs on across references, which is how a chain of steps carries its state from
/// one step to the next.
pub(crate) struct ServoLoop<S: FrictionState, C: ControlState> {
    plant: Plant,
    amp: Amplifier,
    inv_kf: f64,
    quantiser: Quantiser,
    rng: NoiseRng,
    sensor_noise: f64,
    force_noise: f64,
    limit: f64,
    period: f64,
    has_friction: bool,
    /// Feedforward of the interval in which each command acts (and the gains are not zero).
    interval_ff: bool,
    ps: PlantState<S>,
    cs: C,
    pending: Vec<f64>,
    slot: usize,
    /// Samples simulated so far.
    k: usize,
}

impl<S: FrictionState, C: ControlState> ServoLoop<S, C> {
    /// A loop at `start` with true friction `model` (ignored on a friction-free stage) and
    /// control law `law`, about to follow a reference whose first position is `r0` \[m\].
    pub(crate) fn new<M: FrictionModel<State = S>, L: ControlLaw<State = C>>(
        stage: &Stage,
        model: &M,
        law: &L,
        r0: f64,
        seed: u64,
        start: &Start,
    ) -> Result<Self> {
        stage.validate()?;
        law.validate()?;
        let x0 = match start.position {
            Some(p) => finite("start.position", p, "m")?,
            None => r0,
        };
        finite("start.velocity", start.velocity, "m/s")?;
        let has_friction = stage.friction.is_some();
        let fr0 = if has_friction { start.friction } else { 0.0 };
        let period = stage.period();
        let amp = stage.amplifier();
        let quantiser = stage.encoder().quantiser();
        let ps = PlantState {
            x: x0,
            v: start.velocity,
            deflection: 0.0,
            deflection_rate: 0.0,
            current: 0.0,
            friction: model.state(fr0).map_err(|_| NiasaError::InvalidParameter {
                name: "start.friction",
                value: fr0,
                unit: "N",
                reason: "initial friction must lie within the model's force bound",
            })?,
        };
        let first_measure = quantiser.measure(x0);
        let cs = law.start(
            period,
            amp.force_limit(),
            &ControlStart {
                reference: r0,
                measured: first_measure,
                resolution: stage.encoder_resolution,
                error: r0 - first_measure,
                friction_model: start.friction_model,
                integral: start.integrator,
                delay: stage.delay_samples,
                precision: start.controller_precision,
            },
        )?;
        Ok(Self {
            plant: Plant::new(stage),
            amp,
            inv_kf: 1.0 / amp.force_constant,
            quantiser,
            rng: NoiseRng::seed_from_u64(seed),
            sensor_noise: stage.sensor_noise,
            force_noise: stage.force_noise,
            limit: 10.0 * stage.travel,
            period,
            has_friction,
            interval_ff: law.pid().interval_feedforward(),
            pending: vec![cs.integral(); stage.delay_samples],
            slot: 0,
            ps,
            cs,
            k: 0,
        })
    }

    /// Replaces the true friction's parameters (e.g. a new draw for the next step), keeping its
    /// force (clipped to the new bound) and its remembered direction. No-op on a friction-free
    /// stage.
    pub(crate) fn set_friction(&mut self, model: &S::Model) {
        if self.has_friction {
            self.plant.set_friction(&mut self.ps, model);
        }
    }

    /// Before the first sample of a loop that starts at rest: with interval feedforward, the
    /// delay line's held outputs gain the feedforward of the first `delay_samples` intervals of
    /// `reference` (slot i is applied over interval i).
    fn prime(&mut self, reference: &Reference) {
        if self.k != 0 || !self.interval_ff {
            return;
        }
        for (i, held) in self.pending.iter_mut().enumerate() {
            let (vff, aff) = reference.interval_mean(i, self.period);
            let sff = reference.interval_snap(i, self.period);
            *held += self.cs.feedforward(vff, aff, sff);
        }
    }

    /// Runs every sample of `reference` (already checked), recording into `rec`.
    pub(crate) fn run<R: Recorder>(&mut self, reference: &Reference, rec: &mut R) -> Result<()> {
        self.prime(reference);
        for j in 0..reference.position.len() {
            self.sample(reference, j, rec)?;
        }
        Ok(())
    }

    /// Runs `loops` (all of one stage) side by side for `n` samples, each along its own
    /// reference from its own first sample (`references[i]`: the reference and the index of its
    /// first sample to run; every reference has at least `n` samples from there) into its own
    /// recorder. Every loop does exactly the arithmetic it would do alone — results are bit
    /// for bit those of [`ServoLoop::run`] — but the plant substeps of groups of four loops are
    /// interleaved, or on the AVX2 path run in one vector register, and groups of eight in two
    /// ([`Plant::advance_lanes`], [`crate::simd::Simd::plant_group`], on the instruction-set
    /// path [`crate::simd::selected`]), so that their independent dependency chains (one `exp`
    /// per substep) overlap in the processor; the noise draws of a group of four come from
    /// their four streams at once (`crate::noise::normals_four`); fewer than four left over
    /// run one by one. On the AVX2 path, two to eight loops of the campaigns' common case run
    /// whole samples in vector registers instead (`lanes`, as four or eight lanes: the same
    /// bits).
    pub(crate) fn run_lockstep<R: Recorder>(
        loops: &mut [ServoLoop<S, C>],
        references: &[(&Reference, usize)],
        n: usize,
        recs: &mut [R],
    ) -> Result<()> {
        debug_assert!(references
            .iter()
            .all(|(r, first)| first + n <= r.position.len()));
        let m = loops.len();
        for (servo, (reference, _)) in loops.iter_mut().zip(references) {
            servo.prime(reference);
        }
        let mut drive = vec![(0.0, 0.0, 0.0); m];
        // The plant (every loop's: one stage), copied once: copied per sample, the ~300-byte
        // struct was a memcpy call per sample and group.
        let Some(plant) = loops.first().map(|l| l.plant) else {
            return Ok(());
        };
        let simd = crate::simd::selected()?;
        // One stage, so one noise level: every loop draws the same count a sample.
        let draws = loops.first().map_or(0, |l| l.draws());
        debug_assert!(loops.iter().all(|l| l.draws() == draws));
        let eights = simd.plant_group() == 8;
        // The whole-sample kernel where it has a form of these loops, then (for every other
        // case, or after a sample it could not tell from a divergence) lane by lane.
        #[cfg(target_arch = "x86_64")]
        let from = match lanes::run(loops, references, n, recs, simd) {
            Some(ran) => ran?,
            None => 0,
        };
        #[cfg(not(target_arch = "x86_64"))]
        let from = 0;
        for j in from..n {
            for (g, group) in loops.chunks_mut(4).enumerate() {
                let Ok(four) = <&mut [ServoLoop<S, C>; 4]>::try_from(&mut *group) else {
                    for (k, servo) in group.iter_mut().enumerate() {
                        let l = 4 * g + k;
                        let (reference, first) = references[l];
                        drive[l] = servo.control(reference, first + j, &mut recs[l]);
                    }
                    continue;
                };
                let normals = normals_four(four.each_mut().map(|s| &mut s.rng), draws, simd);
                for (k, servo) in four.iter_mut().enumerate() {
                    let l = 4 * g + k;
                    let (reference, first) = references[l];
                    let noise = servo.noise_of([normals[0][k], normals[1][k]]);
                    drive[l] = servo.control_with(reference, first + j, noise, &mut recs[l]);
                }
            }
            // Groups of eight where the path runs them in one call, then of four, then one by
            // one.
            let mut l = 0;
            while eights && l + 8 <= m {
                Self::advance_group::<8>(&plant, &mut loops[l..l + 8], &drive[l..], simd);
                l += 8;
            }
            while l + 4 <= m {
                Self::advance_group::<4>(&plant, &mut loops[l..l + 4], &drive[l..], simd);
                l += 4;
            }
            for (servo, &(i_cmd, noise_f, _)) in loops[l..].iter_mut().zip(&drive[l..]) {
                plant.advance(&mut servo.ps, i_cmd, noise_f);
            }
            for l in 0..m {
                loops[l].finish_sample(drive[l].2)?;
            }
        }
        Ok(())
    }

    /// The plant step of `N` loops side by side ([`Plant::advance_lanes`]), each under its
    /// current command and force disturbance in `drive` (from [`ServoLoop::control_with`]).
    #[inline(always)]
    fn advance_group<const N: usize>(
        plant: &Plant,
        group: &mut [ServoLoop<S, C>],
        drive: &[(f64, f64, f64)],
        simd: crate::simd::Simd,
    ) {
        debug_assert_eq!(group.len(), N);
        if let Ok(group) = <&mut [ServoLoop<S, C>; N]>::try_from(group) {
            plant.advance_lanes(
                group.each_mut().map(|s| &mut s.ps),
                core::array::from_fn(|l| drive[l].0),
                core::array::from_fn(|l| drive[l].1),
                simd,
            );
        }
    }

    /// Sample `j` of `reference`.
    #[inline(always)]
    fn sample<R: Recorder>(&mut self, reference: &Reference, j: usize, rec: &mut R) -> Result<()> {
        let (i_cmd, noise_f, u) = self.control(reference, j, rec);
        self.plant.advance(&mut self.ps, i_cmd, noise_f);
        self.finish_sample(u)
    }

    /// The standard-normal draws a sample takes from the noise stream: the sensor's, then the
    /// force's, each when its level is not zero (a draw of a zero level would still move the
    /// stream).
    fn draws(&self) -> usize {
        usize::from(self.sensor_noise > 0.0) + usize::from(self.force_noise > 0.0)
    }

    /// Sample `j`'s noise: the sensor noise \[m\] and the force disturbance \[N\] from
    /// `normals`, this sample's [`ServoLoop::draws`] draws in order.
    #[inline(always)]
    fn noise_of(&self, normals: [f64; 2]) -> (f64, f64) {
        let (sn, fnz) = (self.sensor_noise, self.force_noise);
        let noise_x = if sn > 0.0 { sn * normals[0] } else { 0.0 };
        let noise_f = if fnz > 0.0 {
            fnz * normals[usize::from(sn > 0.0)]
        } else {
            0.0
        };
        (noise_x, noise_f)
    }

    /// The first part of sample `j`: noise (this loop's draws), then [`ServoLoop::control_with`].
    #[inline(always)]
    fn control<R: Recorder>(
        &mut self,
        reference: &Reference,
        j: usize,
        rec: &mut R,
    ) -> (f64, f64, f64) {
        let mut normals = [0.0; 2];
        for n in normals.iter_mut().take(self.draws()) {
            *n = self.rng.normal();
        }
        let noise = self.noise_of(normals);
        self.control_with(reference, j, noise, rec)
    }

    /// Sample `j` after its noise `(sensor [m], force [N])`: measurement, controller, delay
    /// line, amplifier, record. Returns the current command \[A\], the force disturbance \[N\]
    /// and the controller output \[N\] for the plant step that follows.
    #[inline(always)]
    fn control_with<R: Recorder>(
        &mut self,
        reference: &Reference,
        j: usize,
        (noise_x, noise_f): (f64, f64),
        rec: &mut R,
    ) -> (f64, f64, f64) {
        let delay = self.pending.len();
        let measured = self.quantiser.measure(self.ps.x + noise_x);
        let r = reference.position[j];
        let (vff, aff, sff) = if self.interval_ff {
            let (vff, aff) = reference.interval_mean(j + delay, self.period);
            (vff, aff, reference.interval_snap(j + delay, self.period))
        } else {
            (reference.velocity[j], reference.acceleration[j], 0.0)
        };
        let u = self.cs.step(r, vff, aff, sff, measured);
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
        rec.record(&Sample {
            t: self.k as f64 * self.period,
            reference: r,
            position: self.ps.x,
            velocity: self.ps.v,
            current: self.ps.current,
            friction: self.ps.friction.force(),
            measured,
            control: u,
            friction_model: self.cs.model_force(),
            integrator: self.cs.integral(),
        });
        (i_cmd, noise_f, u)
    }

    /// The end of a sample, after the plant step: the clock, and the divergence check on the
    /// new state and the controller output `u` \[N\].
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
                reason: if !u.is_finite() {
                    "the controller's command is not finite"
                } else if ps.x.is_finite() && ps.v.is_finite() {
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
    check_reference(reference, controller.base().ksff)?;
    stage.validate()?;
    check_travel(stage, reference, start)?;
    let r0 = match (start.position, reference.position.first()) {
        (_, Some(&r)) => r,
        (Some(p), None) => p,
        (None, None) => 0.0,
    };
    let friction = stage.friction.unwrap_or(Friction::Dahl(NO_FRICTION));
    crate::friction::with_friction!(friction, |model| crate::control::with_controller!(
        controller,
        |law| {
            let mut servo = ServoLoop::new(stage, &model, law, r0, seed, start)?;
            let mut trace = Trace::with_capacity(reference.position.len(), reference.move_end)?;
            servo.run(reference, &mut trace)?;
            Ok(trace)
        }
    ))
}
