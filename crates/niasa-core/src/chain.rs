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

use std::cell::Cell;

use crate::control::{ControlLaw, Controller};
use crate::error::{buffer, finite, positive, sample_count, NiasaError, Result};
use crate::friction::{Friction, FrictionModel};
use crate::metrics::{MetricSettings, StepMetrics};
use crate::plant::NO_FRICTION;
use crate::profile::{PointToPoint, Reference};
use crate::sim::{ServoLoop, Start};
use crate::stage::Stage;
use crate::trace::ErrorRecord;

/// Buffers of 8-byte values sized by a chain step's samples: the reference (4, its jerk
/// included), its cached shape (4) and the error record.
const STEP_CHANNELS: usize = 9;

/// Most bytes of buffers a thread keeps for its next [`run_chains`] ([`Scratch`]); more (very
/// long records) are freed at the end of the call.
const RETAINED_BYTES: usize = 64 << 20;

/// Most step shapes a thread keeps from one [`run_chains`] call to the next.
const RETAINED_SHAPES: usize = 16;

/// The buffers sized by a step's samples that a thread reuses from one [`run_chains`] call to
/// the next: the lanes' references and error records, and the step shapes of the last batch's
/// move. A campaign runs thousands of batches on each pool thread; allocated afresh each time,
/// their few megabytes came back from the system page by page once the long-lived results of
/// earlier batches fragmented the thread's heap (the allocator had returned the freed pages:
/// from ~20 to ~500 page faults per batch over a 20 × 20 map). Reusing them changes no value.
#[derive(Default)]
struct Scratch {
    references: Vec<Reference>,
    records: Vec<ErrorRecord>,
    shapes: Shapes,
}

impl Scratch {
    /// Bytes held by the buffers.
    fn bytes(&self) -> usize {
        let f = std::mem::size_of::<f64>();
        let reference = |r: &Reference| {
            f * (r.position.capacity()
                + r.velocity.capacity()
                + r.acceleration.capacity()
                + r.jerk.capacity()
                + r.injection.capacity())
                + 3 * f * r.lookahead.capacity()
        };
        self.references.iter().map(reference).sum::<usize>()
            + self
                .shapes
                .entries
                .iter()
                .map(|(_, r)| reference(r))
                .sum::<usize>()
            + f * self.records.iter().map(|r| r.0.capacity()).sum::<usize>()
    }
}

thread_local! {
    /// This thread's [`Scratch`], taken for the length of a [`run_chains`] call.
    static SCRATCH: Cell<Scratch> = Cell::new(Scratch::default());
}

/// Empties `record` and makes room for `n` samples, fallibly.
fn ready(record: &mut ErrorRecord, n: usize) -> Result<()> {
    record.0.clear();
    if record.0.capacity() < n {
        record.0 = buffer("record", n)?;
    }
    Ok(())
}

/// The move every step of a chain makes (SI units).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct StepMove {
    /// Acceleration limit \[m/s²\].
    pub accel: f64,
    /// Velocity limit \[m/s\].
    pub vmax: Option<f64>,
    /// Jerk limit \[m/s³\].
    pub jerk: Option<f64>,
    /// Snap limit \[m/s⁴\] ([`PointToPoint::snap_limited`]; needs `jerk`).
    pub snap: Option<f64>,
    /// Record after the move ends \[s\].
    pub record: f64,
}

impl StepMove {
    /// The profile of a step of `distance` \[m\] under these limits.
    pub fn profile(&self, distance: f64) -> Result<PointToPoint> {
        let plan = PointToPoint::new(distance, self.accel, self.vmax, self.jerk)?;
        match self.snap {
            Some(snap) => plan.snap_limited(snap),
            None => Ok(plan),
        }
    }
}

/// One step: where it goes and the true friction while it runs.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ChainStep {
    /// Target position \[m\].
    pub target: f64,
    /// True friction during the step, a model of the stage's friction family; `None` keeps
    /// the stage's own.
    pub friction: Option<Friction>,
    /// Whether the step's metrics are kept (a warm-up step's are not).
    pub recorded: bool,
}

/// A chain: where it starts and its steps.
#[derive(Debug, Clone, PartialEq)]
pub struct Chain {
    /// Start position, at rest \[m\].
    pub start: f64,
    /// The steps, in order.
    pub steps: Vec<ChainStep>,
}

/// What every chain of a batch shares: the move of each step and what is measured (given once
/// per batch, checked once).
#[derive(Debug, Clone, PartialEq)]
pub struct ChainSettings {
    /// The move of every step.
    pub step_move: StepMove,
    /// Settling tolerances \[m\].
    pub tolerances: Vec<f64>,
    /// In-position window settings.
    pub metrics: MetricSettings,
    /// The precision every controller of the batch runs in (f32: niasa-control's f32 build
    /// on integer counts, as on a drive).
    pub controller_precision: crate::control::Precision,
}

impl ChainSettings {
    /// Checks every setting; the error names the parameter and its unit.
    pub fn validate(&self) -> Result<()> {
        let Self {
            ref step_move,
            ref tolerances,
            metrics: ref settings,
            controller_precision: _,
        } = *self;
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
        // The profile limits.
        step_move.profile(1.0).map(|_| ())
    }
}

/// Runs `chain` with `settings` under `controller` with noise seed `seed` and returns the
/// metrics of each recorded step, in order.
pub fn run_chain(
    stage: &Stage,
    settings: &ChainSettings,
    controller: &Controller,
    chain: &Chain,
    seed: u64,
) -> Result<Vec<StepMetrics>> {
    let mut lanes = run_chains(stage, settings, &[(*controller, chain, seed)])?;
    Ok(lanes.pop().unwrap_or_default())
}

/// Runs several chains — each `(controller, chain, seed)`, all with `settings` — in lock-step in
/// one thread and
/// returns each chain's metrics, bit for bit what [`run_chain`] returns for it alone.
///
/// Chains whose steps have the same sample counts (e.g. every pass of a campaign) advance
/// sample by sample side by side, which lets the processor overlap their independent
/// dependency chains; the others run one after the other.
pub fn run_chains(
    stage: &Stage,
    settings: &ChainSettings,
    lanes: &[(Controller, &Chain, u64)],
) -> Result<Vec<Vec<StepMetrics>>> {
    settings.validate()?;
    // One group per controller kind, in order of appearance; each group runs generic code.
    let mut groups: Vec<Vec<usize>> = Vec::new();
    for (i, (c, _, _)) in lanes.iter().enumerate() {
        let kind = std::mem::discriminant(c);
        match groups
            .iter_mut()
            .find(|g| std::mem::discriminant(&lanes[g[0]].0) == kind)
        {
            Some(g) => g.push(i),
            None => groups.push(vec![i]),
        }
    }
    let friction = stage.friction.unwrap_or(Friction::Dahl(NO_FRICTION));
    let mut scratch = SCRATCH.take();
    let out = run_groups(stage, settings, lanes, friction, &groups, &mut scratch);
    if scratch.bytes() <= RETAINED_BYTES {
        SCRATCH.set(scratch);
    }
    out
}

/// [`run_chains`] of `lanes` in `groups` (indices into `lanes`, one controller kind each) on a
/// stage whose friction is `friction`, with this thread's buffers `scratch`.
fn run_groups(
    stage: &Stage,
    settings: &ChainSettings,
    lanes: &[(Controller, &Chain, u64)],
    friction: Friction,
    groups: &[Vec<usize>],
    scratch: &mut Scratch,
) -> Result<Vec<Vec<StepMetrics>>> {
    scratch
        .shapes
        .keep_for(settings.step_move, stage.sample_rate);
    let mut out: Vec<Vec<StepMetrics>> = vec![Vec::new(); lanes.len()];
    for group in groups {
        let results = crate::friction::with_friction!(
            friction,
            |model| crate::control::with_controller!(lanes[group[0]].0, |first| {
                let typed = group
                    .iter()
                    .map(|&i| {
                        let (c, chain, seed) = &lanes[i];
                        Ok((from_controller(first, c)?, *chain, *seed))
                    })
                    .collect::<Result<Vec<_>>>()?;
                run_group(stage, settings, &model, &typed, scratch)?
            })
        );
        for (&i, r) in group.iter().zip(results) {
            out[i] = r;
        }
    }
    Ok(out)
}

/// The law of `c`, of the same kind as `_like`.
fn from_controller<L: ControlLaw>(_like: L, c: &Controller) -> Result<L> {
    L::from_family(c).ok_or_else(|| NiasaError::Inconsistent {
        name: "controller",
        reason: "lanes of one group must have one controller kind".into(),
    })
}

/// [`run_chains`] for lanes of one control law `L` on a stage whose friction is `model`.
fn run_group<M: FrictionModel, L: ControlLaw>(
    stage: &Stage,
    settings: &ChainSettings,
    model: &M,
    lanes: &[(L, &Chain, u64)],
    scratch: &mut Scratch,
) -> Result<Vec<Vec<StepMetrics>>> {
    let fs = stage.sample_rate;
    let period = stage.period();
    let mut prepared = lanes
        .iter()
        .map(|(law, chain, seed)| {
            let reference = scratch.references.pop().unwrap_or_default();
            Lane::new(stage, settings, model, law, chain, *seed, reference)
        })
        .collect::<Result<Vec<_>>>()?;
    let Scratch {
        references,
        records: spare_records,
        shapes,
    } = scratch;
    let together = match prepared.first() {
        Some(first) => {
            let sched = first.plan.schedule(fs);
            prepared.iter().all(|l| l.plan.schedule(fs) == sched)
        }
        None => true,
    };
    // A record per lane side by side; one, reused, for lanes run one after the other.
    let mut records: Vec<ErrorRecord> = (0..if together { prepared.len() } else { 1 })
        .map(|_| spare_records.pop().unwrap_or_default())
        .collect();
    let run = if together {
        run_side_by_side(&mut prepared, &mut records, shapes, fs, period)
    } else {
        prepared
            .iter_mut()
            .try_for_each(|lane| lane.run_all(shapes, fs, period, &mut records[0]))
    };
    spare_records.append(&mut records);
    references.extend(
        prepared
            .iter_mut()
            .map(|l| std::mem::take(&mut l.reference)),
    );
    run?;
    Ok(prepared.into_iter().map(|l| l.out).collect())
}

/// Runs `lanes` (the same sample count in every step) sample by sample side by side, step by
/// step, recording lane `i`'s steps into `records[i]`.
fn run_side_by_side<M: FrictionModel, L: ControlLaw>(
    lanes: &mut [Lane<'_, M, L>],
    records: &mut [ErrorRecord],
    shapes: &mut Shapes,
    fs: f64,
    period: f64,
) -> Result<()> {
    let steps = lanes.first().map_or(0, |l| l.plan.chain.steps.len());
    for j in 0..steps {
        for l in lanes.iter_mut() {
            l.begin_step(shapes, j, fs)?;
        }
        let mut servos: Vec<ServoLoop<M::State, L::State>> = Vec::new();
        // Move the loops out, run them side by side, and put them back.
        for l in lanes.iter_mut() {
            servos.push(l.servo.take().expect("loop present"));
        }
        let n = lanes.first().map_or(0, |l| l.reference.position.len());
        for r in records.iter_mut() {
            ready(r, n)?;
        }
        let run = ServoLoop::run_lockstep(
            &mut servos,
            &lanes.iter().map(|l| &l.reference).collect::<Vec<_>>(),
            records,
        );
        for (l, servo) in lanes.iter_mut().zip(servos) {
            l.servo = Some(servo);
        }
        run?;
        for (l, record) in lanes.iter_mut().zip(records.iter()) {
            l.end_step(j, record, period);
        }
    }
    Ok(())
}

/// One chain being run: its plan (the part that does not depend on the friction model or the
/// law, compiled once), its loop, its validated friction per step, the reference and direction
/// of its current step (the buffers reused from step to step), its results so far.
struct Lane<'a, M: FrictionModel, L: ControlLaw> {
    plan: Plan<'a>,
    servo: Option<ServoLoop<M::State, L::State>>,
    params: Vec<M>,
    reference: Reference,
    direction: f64,
    out: Vec<StepMetrics>,
}

impl<'a, M: FrictionModel, L: ControlLaw> Lane<'a, M, L> {
    /// A lane of `chain` whose steps' references go into `reference`'s buffers; `settings` are
    /// checked by [`run_chains`].
    fn new(
        stage: &Stage,
        settings: &'a ChainSettings,
        model: &M,
        law: &L,
        chain: &'a Chain,
        seed: u64,
        reference: Reference,
    ) -> Result<Self> {
        let Chain { start, ref steps } = *chain;
        finite("start", start, "m")?;
        let params: Vec<M> = steps
            .iter()
            .enumerate()
            .map(|(j, s)| {
                finite("target", s.target, "m")?;
                let m = match &s.friction {
                    Some(f) => f.model::<M>("friction")?,
                    None => *model,
                };
                m.validate().map_err(|e| NiasaError::Inconsistent {
                    name: "friction",
                    reason: format!("step {j}: {e}"),
                })?;
                Ok(m)
            })
            .collect::<Result<_>>()?;
        let servo = ServoLoop::new(
            stage,
            model,
            law,
            start,
            seed,
            &Start {
                position: Some(start),
                controller_precision: settings.controller_precision,
                ..Start::default()
            },
        )?;
        let lookahead = if law.pid().interval_feedforward() {
            stage.delay_samples + 1
        } else {
            0
        };
        Ok(Self {
            plan: Plan::new(chain, settings, lookahead, stage.sample_rate)?,
            servo: Some(servo),
            params,
            reference,
            direction: 0.0,
            out: Vec::with_capacity(steps.len()),
        })
    }

    /// Sets the friction for step `j` and makes its reference and direction current.
    fn begin_step(&mut self, shapes: &mut Shapes, j: usize, fs: f64) -> Result<()> {
        self.direction = self.plan.reference(shapes, j, fs, &mut self.reference)?;
        if let Some(servo) = self.servo.as_mut() {
            servo.set_friction(&self.params[j]);
        }
        Ok(())
    }

    /// Reduces step `j`'s record to its metrics (if the step is recorded).
    fn end_step(&mut self, j: usize, record: &ErrorRecord, period: f64) {
        let (reference, direction) = (&self.reference, self.direction);
        if let Some(m) = self.plan.metrics(j, reference, direction, record, period) {
            self.out.push(m);
        }
    }

    /// Runs every step alone, recording each into `record`.
    fn run_all(
        &mut self,
        shapes: &mut Shapes,
        fs: f64,
        period: f64,
        record: &mut ErrorRecord,
    ) -> Result<()> {
        for j in 0..self.plan.chain.steps.len() {
            self.begin_step(shapes, j, fs)?;
            ready(record, self.reference.position.len())?;
            if let Some(servo) = self.servo.as_mut() {
                servo.run(&self.reference, record)?;
            }
            self.end_step(j, record, period);
        }
        Ok(())
    }
}

/// Sampled profiles from position 0, by exact step distance, shared by the lanes of a batch
/// (their move and sample rate are the same) and kept for the thread's next batch of the same
/// move ([`Scratch`]): each step only offsets one, the same `from + p` that sampling it would
/// compute. A pattern's steps have a few distances (up and back, each within an ulp or two of
/// the move's distance as the positions round).
#[derive(Default)]
struct Shapes {
    /// The move and sample rate \[Hz\] the shapes are of.
    of: Option<(StepMove, f64)>,
    entries: Vec<(f64, Reference)>,
}

impl Shapes {
    /// Keeps the shapes if they are of `step_move` at `fs` \[Hz\] (and few), forgets them
    /// otherwise.
    fn keep_for(&mut self, step_move: StepMove, fs: f64) {
        if self.of != Some((step_move, fs)) || self.entries.len() > RETAINED_SHAPES {
            self.entries.clear();
            self.of = Some((step_move, fs));
        }
    }

    /// The shape of a step of `distance` \[m\] (profile `p`, `n` samples at `fs` \[Hz\]).
    fn get(&mut self, distance: f64, p: &PointToPoint, n: usize, fs: f64) -> Result<&Reference> {
        let k = match self.entries.iter().position(|(d, _)| *d == distance) {
            Some(k) => k,
            None => {
                self.entries
                    .push((distance, Reference::point_to_point(p, 0.0, n, fs)?));
                self.entries.len() - 1
            }
        };
        Ok(&self.entries[k].1)
    }
}

/// A chain's steps as references and metrics: everything about a lane that does not depend
/// on the friction model or the law (so compiled once, not once per model and law).
struct Plan<'a> {
    chain: &'a Chain,
    settings: &'a ChainSettings,
    /// Samples of the next step that the interval feedforward reads (`delay_samples + 1`, or 0
    /// without interval feedforward).
    lookahead: usize,
}

impl<'a> Plan<'a> {
    /// The plan of `chain`, every step's length checked at `fs` \[Hz\] before any step
    /// allocates.
    #[inline(never)]
    fn new(
        chain: &'a Chain,
        settings: &'a ChainSettings,
        lookahead: usize,
        fs: f64,
    ) -> Result<Self> {
        let plan = Self {
            chain,
            settings,
            lookahead,
        };
        let mut from = chain.start;
        for s in &chain.steps {
            plan.checked_samples(from, s.target, fs)?;
            from = s.target;
        }
        Ok(plan)
    }

    /// Where step `j` starts \[m\].
    fn from(&self, j: usize) -> f64 {
        if j == 0 {
            self.chain.start
        } else {
            self.chain.steps[j - 1].target
        }
    }

    /// The profile of a step from `from` to `to` \[m\], `None` for a step of zero length.
    fn profile(&self, from: f64, to: f64) -> Option<PointToPoint> {
        // Limits validated by the settings; a non-zero finite distance cannot fail.
        (to != from).then(|| self.settings.step_move.profile(to - from).ok())?
    }

    /// The sample count of every step at `fs` \[Hz\], in order.
    #[inline(never)]
    fn schedule(&self, fs: f64) -> Vec<usize> {
        (0..self.chain.steps.len())
            .map(|j| self.step_samples(self.from(j), self.chain.steps[j].target, fs))
            .collect()
    }

    /// Samples in a step from `from` to `to` \[m\] at `fs` \[Hz\].
    fn step_samples(&self, from: f64, to: f64, fs: f64) -> usize {
        // Every step was checked in `new`.
        self.checked_samples(from, to, fs).unwrap_or(usize::MAX)
    }

    /// [`Plan::step_samples`], or the error naming what makes a step too long: the record, or
    /// the acceleration limit when the move itself is longer.
    fn checked_samples(&self, from: f64, to: f64, fs: f64) -> Result<usize> {
        let d = self.profile(from, to).map_or(0.0, |p| p.duration());
        let m = &self.settings.step_move;
        let (name, value, unit) = if d > m.record {
            ("accel", m.accel, "m/s^2")
        } else {
            ("record", m.record, "s")
        };
        let n = ((d + m.record) * fs).round();
        sample_count(name, value, unit, n, STEP_CHANNELS)
    }

    /// Writes step `j`'s reference into `out` (its buffers reused; shapes from `shapes`) and
    /// returns the step's direction.
    #[inline(never)]
    fn reference(
        &self,
        shapes: &mut Shapes,
        j: usize,
        fs: f64,
        out: &mut Reference,
    ) -> Result<f64> {
        let (from, to) = (self.from(j), self.chain.steps[j].target);
        let n = self.step_samples(from, to, fs);
        let distance = to - from;
        out.position.clear();
        out.injection.clear();
        let mut channels = [&mut out.velocity, &mut out.acceleration, &mut out.jerk];
        for c in channels.iter_mut() {
            c.clear();
        }
        let direction = match self.profile(from, to) {
            Some(p) => {
                let shape = shapes.get(distance, &p, n, fs)?;
                out.position
                    .extend(shape.position.iter().map(|&x| from + x));
                let sources = [&shape.velocity, &shape.acceleration, &shape.jerk];
                for (c, src) in channels.into_iter().zip(sources) {
                    c.extend_from_slice(src);
                }
                out.move_end = shape.move_end;
                distance.signum()
            }
            None => {
                // A hold of `from`.
                out.position.resize(n, from);
                for c in channels {
                    c.resize(n, 0.0);
                }
                out.move_end = 0.0;
                0.0
            }
        };
        out.lookahead = self.lookahead(j + 1, fs);
        Ok(direction)
    }

    /// The first `lookahead` samples `[position, velocity, jerk]` of step `j` (none after the
    /// last step: the chain ends in a hold), which the interval feedforward of the step before
    /// reads.
    fn lookahead(&self, j: usize, fs: f64) -> Vec<[f64; 3]> {
        let Some(step) = self.chain.steps.get(j) else {
            return Vec::new();
        };
        let from = self.from(j);
        let n = self.lookahead.min(self.step_samples(from, step.target, fs));
        match self.profile(from, step.target) {
            Some(p) => (0..n)
                .map(|k| {
                    let [x, v, _, jerk] = p.sample_jerk(k as f64 / fs);
                    [from + x, v, jerk]
                })
                .collect(),
            None => vec![[from, 0.0, 0.0]; n],
        }
    }

    /// Step `j`'s metrics from its record, `None` for a step that is not recorded.
    #[inline(never)]
    fn metrics(
        &self,
        j: usize,
        reference: &Reference,
        direction: f64,
        record: &ErrorRecord,
        period: f64,
    ) -> Option<StepMetrics> {
        self.chain.steps[j].recorded.then(|| {
            StepMetrics::of(
                |k| k as f64 * period,
                &record.0,
                period,
                reference.move_end,
                direction,
                &self.settings.tolerances,
                &self.settings.metrics,
            )
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::control::Precision;
    use crate::Pid;

    fn settings(accel: f64, record: f64) -> ChainSettings {
        ChainSettings {
            step_move: StepMove {
                accel,
                vmax: None,
                jerk: None,
                snap: None,
                record,
            },
            tolerances: vec![3e-9, 100e-9],
            metrics: MetricSettings {
                in_position_tol: 3e-9,
                in_position_window: 0.02,
            },
            controller_precision: Precision::F64,
        }
    }

    /// Fails if a thread's reused buffers carry anything from one call to the next: a step
    /// shape of another move or record kept, a record or reference not emptied, a buffer too
    /// short for a longer step. Each batch must give, after any others in this thread, what it
    /// gives on a fresh thread (no buffers yet), side by side and one lane after the other.
    #[test]
    fn reused_buffers_change_no_result() {
        let stage = Stage::als130h();
        let pid = Pid {
            kp: 4.18e5,
            ki: 4.18e7,
            kd: 894.0,
            derivative_cutoff: Some(500.0),
            kvff: 0.0,
            kaff: 0.0,
            ksff: 0.0,
            feedforward_timing: Default::default(),
        };
        let ctrl = Controller::niasa(pid, 0.01, 4e6, 0.6, 1.0).unwrap();
        let steps = |targets: &[f64]| Chain {
            start: 0.0,
            steps: targets
                .iter()
                .map(|&target| ChainStep {
                    target,
                    friction: None,
                    recorded: true,
                })
                .collect(),
        };
        let (up, long, other) = (steps(&[1e-3, 0.0]), steps(&[2e-3]), steps(&[-1e-3, 0.0]));
        type Batch<'a> = (ChainSettings, Vec<(Controller, &'a Chain, u64)>);
        let batches: Vec<Batch> = vec![
            (settings(1.0, 0.05), vec![(ctrl, &up, 1), (ctrl, &other, 2)]),
            (settings(1.0, 0.08), vec![(ctrl, &up, 1), (ctrl, &long, 3)]),
            (settings(4.0, 0.05), vec![(ctrl, &other, 2); 5]),
            (settings(1.0, 0.05), vec![(ctrl, &long, 3)]),
        ];
        let fresh: Vec<String> = batches
            .iter()
            .map(|(s, lanes)| {
                std::thread::scope(|t| {
                    t.spawn(|| format!("{:?}", run_chains(&stage, s, lanes).unwrap()))
                        .join()
                        .unwrap()
                })
            })
            .collect();
        for _ in 0..2 {
            for ((s, lanes), want) in batches.iter().zip(&fresh) {
                let got = format!("{:?}", run_chains(&stage, s, lanes).unwrap());
                assert_eq!(&got, want, "{s:?}");
            }
        }
    }
}
