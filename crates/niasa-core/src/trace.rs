//! The record of a simulation: one value per control sample and channel (SI units).

use crate::error::{buffer, Result};

/// Channels recorded at each control sample k (time `t[k] = k/sample_rate`).
#[derive(Debug, Clone, PartialEq, Default)]
pub struct Trace {
    /// Time \[s\].
    pub t: Vec<f64>,
    /// Reference position \[m\].
    pub reference: Vec<f64>,
    /// True stage position at `t` \[m\].
    pub position: Vec<f64>,
    /// True stage velocity at `t` \[m/s\].
    pub velocity: Vec<f64>,
    /// Encoder reading at `t` (noise, then quantisation) \[m\].
    pub measured: Vec<f64>,
    /// Position error `reference - measured` \[m\].
    pub error: Vec<f64>,
    /// Coil current over the period starting at `t` \[A\] (after saturation).
    pub current: Vec<f64>,
    /// Controller force command computed at `t` \[N\] (applied after the delay).
    pub control: Vec<f64>,
    /// True friction force at `t` \[N\].
    pub friction: Vec<f64>,
    /// NIASA model friction F̂ after the update at `t` \[N\] (0 for a plain PID).
    pub friction_model: Vec<f64>,
    /// Controller integral term after the update at `t` \[N\].
    pub integrator: Vec<f64>,
    /// Time at which the commanded move ends \[s\].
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

/// What the servo loop hands over at each control sample (SI units).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Sample {
    /// Time \[s\].
    pub t: f64,
    /// Reference position \[m\].
    pub reference: f64,
    /// True position \[m\].
    pub position: f64,
    /// True velocity \[m/s\].
    pub velocity: f64,
    /// Coil current over the coming period \[A\].
    pub current: f64,
    /// True friction force \[N\].
    pub friction: f64,
    /// Encoder reading \[m\].
    pub measured: f64,
    /// Controller output \[N\].
    pub control: f64,
    /// Controller model friction \[N\].
    pub friction_model: f64,
    /// Controller integral term \[N\].
    pub integrator: f64,
}

/// Where the servo loop puts each [`Sample`]: a full [`Trace`], or a lighter record (a chain of
/// steps keeps only the error).
pub trait Recorder {
    /// Records one sample.
    fn record(&mut self, s: &Sample);

    /// The record's errors `reference - measured` \[m\], if it keeps only those (the vector
    /// lanes push them themselves); `None` (the default) for a record that keeps more.
    #[inline(always)]
    fn errors(&mut self) -> Option<&mut Vec<f64>> {
        None
    }
}

impl Recorder for Trace {
    #[inline(always)]
    fn record(&mut self, s: &Sample) {
        self.t.push(s.t);
        self.reference.push(s.reference);
        self.position.push(s.position);
        self.velocity.push(s.velocity);
        self.measured.push(s.measured);
        self.error.push(s.reference - s.measured);
        self.current.push(s.current);
        self.control.push(s.control);
        self.friction.push(s.friction);
        self.friction_model.push(s.friction_model);
        self.integrator.push(s.integrator);
    }
}

/// Records only the position error `reference - measured` \[m\].
#[derive(Debug, Clone, Default)]
pub struct ErrorRecord(pub Vec<f64>);

impl Recorder for ErrorRecord {
    #[inline(always)]
    fn record(&mut self, s: &Sample) {
        self.0.push(s.reference - s.measured);
    }

    #[inline(always)]
    fn errors(&mut self) -> Option<&mut Vec<f64>> {
        Some(&mut self.0)
    }
}
