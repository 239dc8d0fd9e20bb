//! The record of a simulation: one value per control sample and channel (SI units).

use crate::error::{buffer, Result};
use crate::plant::PlantState;

/// Channels recorded at each control sample k (time `t[k] = k/sample_rate`).
#[derive(Debug, Clone, PartialEq, Default)]
pub struct Trace {
    /// Time [s].
    pub t: Vec<f64>,
    /// Reference position [m].
    pub reference: Vec<f64>,
    /// True stage position at `t` [m].
    pub position: Vec<f64>,
    /// True stage velocity at `t` [m/s].
    pub velocity: Vec<f64>,
    /// Encoder reading at `t` (noise, then quantisation) [m].
    pub measured: Vec<f64>,
    /// Position error `reference - measured` [m].
    pub error: Vec<f64>,
    /// Coil current over the period starting at `t` [A] (after saturation).
    pub current: Vec<f64>,
    /// Controller force command computed at `t` [N] (applied after the delay).
    pub control: Vec<f64>,
    /// True friction force at `t` [N].
    pub friction: Vec<f64>,
    /// NIASA model friction F̂ after the update at `t` [N] (0 for a plain PID).
    pub friction_model: Vec<f64>,
    /// Controller integral term after the update at `t` [N].
    pub integrator: Vec<f64>,
    /// Time at which the commanded move ends [s].
    pub move_end: f64,
}

impl Trace {
    /// An empty trace with room for `n` samples, allocated fallibly (an error, not an abort,
    /// when memory runs out).
    pub fn with_capacity(n: usize, move_end: f64) -> Result<Self> {
        let v = || buffer("duration", n);
        Ok(Self {
            t: v()?,
            reference: v()?,
            position: v()?,
            velocity: v()?,
            measured: v()?,
            error: v()?,
            current: v()?,
            control: v()?,
            friction: v()?,
            friction_model: v()?,
            integrator: v()?,
            move_end,
        })
    }

    /// Number of samples.
    pub fn len(&self) -> usize {
        self.t.len()
    }

    /// Whether the trace holds no sample.
    pub fn is_empty(&self) -> bool {
        self.t.is_empty()
    }
}

/// What the servo loop hands over at each control sample: a full [`Trace`], or a lighter record
/// (a chain of steps keeps only the error).
pub trait Recorder {
    /// Records sample at time `t` [s]: reference `reference` [m], plant state, encoder reading
    /// `measured` [m], controller output `control` [N], model friction `friction_model` [N] and
    /// integral term `integrator` [N].
    #[allow(clippy::too_many_arguments)]
    fn record(
        &mut self,
        t: f64,
        reference: f64,
        plant: &PlantState,
        measured: f64,
        control: f64,
        friction_model: f64,
        integrator: f64,
    );
}

impl Recorder for Trace {
    #[inline(always)]
    fn record(
        &mut self,
        t: f64,
        reference: f64,
        plant: &PlantState,
        measured: f64,
        control: f64,
        friction_model: f64,
        integrator: f64,
    ) {
        self.t.push(t);
        self.reference.push(reference);
        self.position.push(plant.x);
        self.velocity.push(plant.v);
        self.measured.push(measured);
        self.error.push(reference - measured);
        self.current.push(plant.current);
        self.control.push(control);
        self.friction.push(plant.friction.force());
        self.friction_model.push(friction_model);
        self.integrator.push(integrator);
    }
}

/// Records only the position error `reference - measured` [m].
#[derive(Debug, Clone, Default)]
pub struct ErrorRecord(pub Vec<f64>);

impl Recorder for ErrorRecord {
    #[inline(always)]
    fn record(
        &mut self,
        _: f64,
        reference: f64,
        _: &PlantState,
        measured: f64,
        _: f64,
        _: f64,
        _: f64,
    ) {
        self.0.push(reference - measured);
    }
}
