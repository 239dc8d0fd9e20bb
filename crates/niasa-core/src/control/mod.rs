//! The controller family: per-sample control laws behind one trait.
//!
//! A law ([`ControlLaw`]) is a small `Copy` set of parameters; its state ([`ControlState`])
//! computes one force command per sample from the reference, the feedforward inputs (chosen by
//! the loop's [`FeedforwardTiming`] rule) and the measured position. The servo loop is generic
//! over the state, so it is compiled once per law and [`Controller`] is matched once per
//! simulation or chain (`with_controller!`, declared with the family: see [`crate::family`]).
//!
//! Members: [`Pid`] (paper eq. 2), [`Niasa`] (eq. 4, a PID whose integral gain follows a Dahl
//! model), and the friction compensators NIASA is compared with: [`FrictionFeedforward`],
//! [`DisturbanceObserver`], [`ResetPid`], [`VariableGainIntegral`], [`Dither`], and NIASA's
//! model-free rival [`Npid`], [`Higs`] (a hybrid integrator-gain system) and a pre-sliding
//! [`FrictionObserver`], [`ImpulsiveControl`] (force pulses for the last nanometres), and [`ExternalController`], a law outside niasa called through
//! niasa-control-ffi's C ABI. Every law is
//! built on a base PID, whose gains and feedforward it exposes. A new law is one file here and one
//! arm of the [`Controller`] declaration.

mod disturbance_observer;
mod dither;
mod external;
mod friction_feedforward;
mod friction_observer;
mod higs;
mod impulsive;
mod law_state;
mod niasa;
mod npid;
mod pid;
mod reset_pid;
mod variable_gain;

pub use disturbance_observer::{DisturbanceObserver, MAX_DELAY, MAX_Q_ORDER};
pub use dither::Dither;
pub use external::{ExternalController, ExternalState, MAX_STATE_SIZE};
pub use friction_feedforward::{Drive, FrictionFeedforward};
pub use friction_observer::FrictionObserver;
pub use higs::Higs;
pub use impulsive::ImpulsiveControl;
pub use law_state::{LawState, Precision, VectorLaw};
pub use niasa::Niasa;
pub use npid::Npid;
pub use pid::{FeedforwardTiming, Pid};
pub use reset_pid::{ResetMode, ResetPid};
pub use variable_gain::VariableGainIntegral;

use crate::error::Result;
use crate::family::Member;
use niasa_control::Real;

/// Where a controller starts: its model friction and integral term.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct ControlStart {
    /// Reference at the first sample \[m\].
    pub reference: f64,
    /// Measured position at the first sample \[m\].
    pub measured: f64,
    /// Encoder resolution \[m/count\] (0: no quantisation); a law that reads counts needs it.
    pub resolution: f64,
    /// Error at the first sample \[m\] (the derivative's previous error).
    pub error: f64,
    /// Model friction F̂ \[N\] of a law with a friction model (ignored by the others).
    pub friction_model: f64,
    /// Integral term \[N\], clamped to the force limit.
    pub integral: f64,
    /// Computational delay of the loop \[control samples\] (a law that models the applied force
    /// needs it).
    pub delay: usize,
    /// The precision the law runs in (f32: niasa-control's f32 build on integer counts).
    pub precision: Precision,
}

/// Parameters of one control law of the family.
pub trait ControlLaw:
    Copy + std::fmt::Debug + PartialEq + Send + Sync + Member<Controller>
{
    /// The law's running state.
    type State: ControlState;

    /// Checks the parameters (the error names the parameter and its unit).
    fn validate(&self) -> Result<()>;

    /// The base PID: gains and feedforward.
    fn pid(&self) -> &Pid;

    /// A fresh state at period `period` \[s\] with the amplifier's force limit `force_limit` \[N\].
    fn start(&self, period: f64, force_limit: f64, start: &ControlStart) -> Result<Self::State>;
}

/// A law whose per-sample arithmetic is niasa-control's (every member but the external law):
/// its SI parameters, their checks, and the conversion to the crate's
/// coefficients in either precision. [`ControlLaw`] follows from it once for every such member
/// of the family: the
/// base PID is checked first, then the law's own parameters; the state is the one adapter
/// [`LawState`] around the crate's law (with the base PID's snap feedforward), in f64 or, for
/// [`Precision::F32`], f32.
pub trait Compensator: Copy + std::fmt::Debug + PartialEq + Send + Sync {
    /// The law's coefficients in niasa-control, in precision `T`.
    type Law<T: Real>: niasa_control::Law<T, State: std::fmt::Debug + Send + Sync>
        + std::fmt::Debug
        + Send
        + Sync;

    /// The base PID: gains and feedforward.
    fn base(&self) -> &Pid;

    /// Checks the law's own parameters (the error names the parameter and its unit).
    fn check(&self) -> Result<()>;

    /// The crate's coefficients for the base PID's SI `gains` in loop `lp`, at `start` (its
    /// computational delay, its start friction); the law's own checks that depend on the loop
    /// (e.g. a frequency below Nyquist) name the parameter with the core's error.
    fn law<T: Real>(
        &self,
        gains: &niasa_control::PidGains,
        lp: &niasa_control::Loop,
        start: &ControlStart,
    ) -> Result<Self::Law<T>>;

    /// The f64 law and its state as the vector lanes run them, for a law they have a form of
    /// ([`VectorLaw`]); `None` (the default) for every other.
    #[inline(always)]
    fn vector_law<'a>(
        law: &'a Self::Law<f64>,
        state: &'a mut law_state::State64<Self>,
    ) -> Option<VectorLaw<'a>> {
        let _ = (law, state);
        None
    }
}

impl<L: Compensator + Member<Controller>> ControlLaw for L {
    type State = LawState<L>;

    fn validate(&self) -> Result<()> {
        self.base().validate()?;
        self.check()
    }

    fn pid(&self) -> &Pid {
        self.base()
    }

    fn start(&self, period: f64, force_limit: f64, start: &ControlStart) -> Result<Self::State> {
        self.validate()?;
        LawState::new(self, period, force_limit, start)
    }
}

/// The running state of a control law.
pub trait ControlState: Copy + std::fmt::Debug + Send + Sync {
    /// One control sample: the force command \[N\] for reference `reference` \[m\], feedforward
    /// velocity `vff` \[m/s\], acceleration `aff` \[m/s²\] and snap `sff` \[m/s⁴\], measured
    /// position `measured` \[m\].
    fn step(&mut self, reference: f64, vff: f64, aff: f64, sff: f64, measured: f64) -> f64;

    /// The feedforward force \[N\] for `vff` \[m/s\], `aff` \[m/s²\] and `sff` \[m/s⁴\] (to
    /// prime the delay line).
    fn feedforward(&self, vff: f64, aff: f64, sff: f64) -> f64;

    /// The law's model friction F̂ \[N\] (0 for a law without a friction model), recorded in the
    /// trace's model-friction channel.
    #[inline(always)]
    fn model_force(&self) -> f64 {
        0.0
    }

    /// The integral term \[N\].
    fn integral(&self) -> f64;

    /// The law's coefficients and state as the vector lanes run them, if they have a form of
    /// this law in this precision ([`VectorLaw`]); `None` (the default) for every other.
    #[inline(always)]
    fn vector_law(&mut self) -> Option<VectorLaw<'_>> {
        None
    }
}

crate::family::family! { $
    /// A controller of any family member.
    ///
    /// Kept inline (friction feedforward holds a friction model by value) so that a controller
    /// is `Copy` and allocation-free, as an embedded controller needs; it is copied once per run.
    #[allow(clippy::large_enum_variant)]
    #[derive(Debug, Clone, Copy, PartialEq)]
    pub enum Controller in control, dispatched by with_controller, tagged by "kind" {
        /// A plain PID.
        Pid(Pid),
        /// PID + NIASA.
        Niasa(Niasa),
        /// PID + model-based friction feedforward.
        FrictionFeedforward(FrictionFeedforward),
        /// PID + disturbance observer.
        DisturbanceObserver(DisturbanceObserver),
        /// PID with a reset integrator.
        ResetPid(ResetPid),
        /// PID with a variable-gain integral.
        VariableGainIntegral(VariableGainIntegral),
        /// PID + dither after each move.
        Dither(Dither),
        /// NPID: the integral gain raised inside an error band.
        Npid(Npid),
        /// PID with a hybrid integrator-gain system for its integrator.
        Higs(Higs),
        /// PID + a Maxwell-slip friction observer.
        FrictionObserver(FrictionObserver),
        /// PID + fixed-width force pulses inside an error band after each move.
        ImpulsiveControl(ImpulsiveControl),
        /// A law from a shared library or a compiled callback, through the C ABI.
        ExternalController(ExternalController),
    }
}

impl Controller {
    /// A plain PID.
    pub fn pid(pid: Pid) -> Self {
        Controller::Pid(pid)
    }

    /// PID + NIASA with design time constant `tau_d` \[s\] and model `sigma_hat` \[N/m\],
    /// `fc_hat` \[N\], `shape` \[-\].
    pub fn niasa(pid: Pid, tau_d: f64, sigma_hat: f64, fc_hat: f64, shape: f64) -> Result<Self> {
        let c = Controller::Niasa(Niasa::new(pid, tau_d, sigma_hat, fc_hat, shape)?);
        c.validate()?;
        Ok(c)
    }

    /// Checks the parameters.
    pub fn validate(&self) -> Result<()> {
        with_controller!(self, |c| c.validate())
    }

    /// The base PID.
    pub fn base(&self) -> &Pid {
        with_controller!(self, |c| c.pid())
    }
}
