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

use crate::control::{ControlLaw, ControlState, Controller};
use crate::error::{buffer, finite, positive, sample_count, NiasaError, Result};
use crate::friction::{Friction, FrictionModel, FrictionState};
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
/// one thread and returns each chain's metrics, bit for bit what [`run_chain`] returns for it
/// alone.
///
/// The chains of each controller kind advance sample by sample side by side, up to eight at
/// once, which lets the processor overlap their independent dependency chains (and, on the
/// AVX2 path, run four plants in one vector register). Chains of unequal steps or lengths run
/// side by side as well: a step that ends before the others' begins the next at once, and a
/// chain that ends leaves its place to the next chain waiting.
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
    let mut prepared = lanes
        .iter()
        .map(|(law, chain, seed)| Lane::new(stage, settings, model, law, chain, *seed))
        .collect::<Result<Vec<_>>>()?;
    let mut places = Places::new(stage.sample_rate, stage.period());
    let run = places.run(&mut prepared, scratch);
    places.release(&mut prepared, scratch);
    run?;
    Ok(prepared.into_iter().map(|l| l.out).collect())
}

/// Most chains of a group that run side by side: two groups of four lanes for
/// [`ServoLoop::run_lockstep`]. The others wait, each taking the place of a chain that ends.
const LANES_AT_ONCE: usize = 8;

/// Where a chain stands in its place: its lane, the next step to begin, and the samples of
/// its current step (`len`) and how many of them have run (`done`).
#[derive(Debug, Clone, Copy)]
struct Place {
    lane: usize,
    next: usize,
    done: usize,
    len: usize,
}

/// The chains running side by side, in one order in three vectors (the loops contiguous, as
/// [`ServoLoop::run_lockstep`] takes them): where each stands, its loop, its step's record;
/// and the stage's sample rate `fs` \[Hz\] and period \[s\].
struct Places<S: FrictionState, C: ControlState> {
    at: Vec<Place>,
    servos: Vec<ServoLoop<S, C>>,
    records: Vec<ErrorRecord>,
    fs: f64,
    period: f64,
}

impl<S: FrictionState, C: ControlState> Places<S, C> {
    /// No chain yet, on a stage of sample rate `fs` \[Hz\] and period `period` \[s\].
    fn new(fs: f64, period: f64) -> Self {
        Self {
            at: Vec::with_capacity(LANES_AT_ONCE),
            servos: Vec::with_capacity(LANES_AT_ONCE),
            records: Vec::with_capacity(LANES_AT_ONCE),
            fs,
            period,
        }
    }

    /// Runs every chain of `lanes`, in order of entry, up to [`LANES_AT_ONCE`] side by side:
    /// each segment runs, in lock-step, as many samples as the place nearest the end of its
    /// step has left; then every step that has run all its samples ends (its metrics taken),
    /// its chain's next step begins, and a chain that has no next step leaves its place to the
    /// next waiting chain. Chains of unequal steps or lengths so keep the places full; each
    /// chain's arithmetic is that of the chain alone, wherever and beside whatever it runs.
    fn run<M: FrictionModel<State = S>, L: ControlLaw<State = C>>(
        &mut self,
        lanes: &mut [Lane<'_, M, L>],
        scratch: &mut Scratch,
    ) -> Result<()> {
        let mut waiting = 0..lanes.len();
        loop {
            // Fill the places, again while chains leave them at once (no steps left).
            loop {
                while self.at.len() < LANES_AT_ONCE {
                    let Some(i) = waiting.next() else { break };
                    self.enter(&mut lanes[i], i, scratch);
                }
                self.turn_steps(lanes, scratch)?;
                if self.at.len() == LANES_AT_ONCE || waiting.is_empty() {
                    break;
                }
            }
            let Some(n) = self.at.iter().map(|p| p.len - p.done).min() else {
                return Ok(());
            };
            let references: Vec<(&Reference, usize)> = self
                .at
                .iter()
                .map(|p| (&lanes[p.lane].reference, p.done))
                .collect();
            ServoLoop::run_lockstep(&mut self.servos, &references, n, &mut self.records)?;
            for p in &mut self.at {
                p.done += n;
            }
        }
    }

    /// Gives lane `i` a place (its loop, a reference buffer and a record from `scratch`),
    /// before its first step.
    fn enter<M: FrictionModel<State = S>, L: ControlLaw<State = C>>(
        &mut self,
        lane: &mut Lane<'_, M, L>,
        i: usize,
        scratch: &mut Scratch,
    ) {
        let Some(servo) = lane.servo.take() else {
            return;
        };
        lane.reference = scratch.references.pop().unwrap_or_default();
        self.servos.push(servo);
        self.records.push(scratch.records.pop().unwrap_or_default());
        self.at.push(Place {
            lane: i,
            next: 0,
            done: 0,
            len: 0,
        });
    }

    /// In every place whose step has run all its samples: ends that step, begins the next
    /// (again, while they have no samples), or, after the chain's last, empties the place.
    fn turn_steps<M: FrictionModel<State = S>, L: ControlLaw<State = C>>(
        &mut self,
        lanes: &mut [Lane<'_, M, L>],
        scratch: &mut Scratch,
    ) -> Result<()> {
        let mut k = 0;
        while k < self.at.len() {
            let p = &mut self.at[k];
            if p.done < p.len {
                k += 1;
                continue;
            }
            let lane = &mut lanes[p.lane];
            if p.next > 0 {
                lane.end_step(p.next - 1, &self.records[k], self.period);
            }
            if p.next < lane.plan.chain.steps.len() {
                lane.begin_step(&mut self.servos[k], &mut scratch.shapes, p.next, self.fs)?;
                (p.next, p.done, p.len) = (p.next + 1, 0, lane.reference.position.len());
                ready(&mut self.records[k], p.len)?;
            } else {
                self.leave(k, lane, scratch);
            }
        }
        Ok(())
    }

    /// Empties place `k` (of `lane`), its buffers back to `scratch`.
    fn leave<M: FrictionModel<State = S>, L: ControlLaw<State = C>>(
        &mut self,
        k: usize,
        lane: &mut Lane<'_, M, L>,
        scratch: &mut Scratch,
    ) {
        self.at.swap_remove(k);
        self.servos.swap_remove(k);
        scratch.records.push(self.records.swap_remove(k));
        scratch.references.push(std::mem::take(&mut lane.reference));
    }

    /// Empties every place (after an error: the buffers go back to `scratch` all the same).
    fn release<M: FrictionModel<State = S>, L: ControlLaw<State = C>>(
        &mut self,
        lanes: &mut [Lane<'_, M, L>],
        scratch: &mut Scratch,
    ) {
        while let Some(p) = self.at.last() {
            let lane = p.lane;
            self.leave(self.at.len() - 1, &mut lanes[lane], scratch);
        }
    }
}

/// One chain being run: its plan (the part that does not depend on the friction model or the
/// law, compiled once), its loop (until it takes a place: [`Places`]), its validated friction
/// per step, the reference and direction of its current step (the buffers reused from step to
/// step), its results so far.
struct Lane<'a, M: FrictionModel, L: ControlLaw> {
    plan: Plan<'a>,
    servo: Option<ServoLoop<M::State, L::State>>,
    params: Vec<M>,
    reference: Reference,
    direction: f64,
    out: Vec<StepMetrics>,
}

impl<'a, M: FrictionModel, L: ControlLaw> Lane<'a, M, L> {
    /// A lane of `chain` (its reference buffer given when it takes a place); `settings` are
    /// checked by [`run_chains`].
    fn new(
        stage: &Stage,
        settings: &'a ChainSettings,
        model: &M,
        law: &L,
        chain: &'a Chain,
        seed: u64,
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
            reference: Reference::default(),
            direction: 0.0,
            out: Vec::with_capacity(steps.len()),
        })
    }

    /// Sets `servo`'s friction (the loop of this lane) for step `j` and makes the step's
    /// reference and direction current.
    fn begin_step(
        &mut self,
        servo: &mut ServoLoop<M::State, L::State>,
        shapes: &mut Shapes,
        j: usize,
        fs: f64,
    ) -> Result<()> {
        self.direction = self.plan.reference(shapes, j, fs, &mut self.reference)?;
        servo.set_friction(&self.params[j]);
        Ok(())
    }

    /// Reduces step `j`'s record to its metrics (if the step is recorded).
    fn end_step(&mut self, j: usize, record: &ErrorRecord, period: f64) {
        let (reference, direction) = (&self.reference, self.direction);
        if let Some(m) = self.plan.metrics(j, reference, direction, record, period) {
            self.out.push(m);
        }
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
