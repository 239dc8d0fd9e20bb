//! The controller family: per-sample control laws behind one trait.
//!
//! A law ([`ControlLaw`]) is a small `Copy` set of parameters; its state ([`ControlState`])
//! computes one force command per sample from the reference, the feedforward inputs (chosen by
//! the loop's [`FeedforwardTiming`] rule) and the measured position. The servo loop is generic
//! over the state, so it is compiled once per law and [`Controller`] is matched once per
//! simulation or chain ([`with_controller!`](crate::with_controller)).
//!
//! Members: [`Pid`] (paper eq. 2) and [`Niasa`] (eq. 4, a PID whose integral gain follows a
//! Dahl model). Every law is built on a base PID, whose gains and feedforward it exposes. A new
//! law is one file here and one arm of [`Controller`].

mod niasa;
mod pid;

pub use niasa::{Niasa, NiasaState};
pub use pid::{FeedforwardTiming, Pid, PidCore, PidState};

use crate::error::Result;

/// Where a controller starts: its model friction and integral term.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct ControlStart {
    /// Measured position at the first sample [m].
    pub measured: f64,
    /// Error at the first sample [m] (the derivative's previous error).
    pub error: f64,
    /// Model friction F̂ [N] of a law with a friction model (ignored by the others).
    pub friction_model: f64,
    /// Integral term [N], clamped to the force limit.
    pub integral: f64,
}

/// Parameters of one control law of the family.
pub trait ControlLaw: Copy + std::fmt::Debug + PartialEq + Send + Sync {
    /// The law's running state.
    type State: ControlState;

    /// Checks the parameters (the error names the parameter and its unit).
    fn validate(&self) -> Result<()>;

    /// The base PID: gains and feedforward.
    fn pid(&self) -> &Pid;

    /// A fresh state at period `period` [s] with the amplifier's force limit `force_limit` [N].
    fn start(&self, period: f64, force_limit: f64, start: &ControlStart) -> Result<Self::State>;
}

/// The running state of a control law.
pub trait ControlState: Copy + std::fmt::Debug + Send + Sync {
    /// One control sample: the force command [N] for reference `reference` [m], feedforward
    /// velocity `vff` [m/s] and acceleration `aff` [m/s²], measured position `measured` [m].
    fn step(&mut self, reference: f64, vff: f64, aff: f64, measured: f64) -> f64;

    /// The feedforward force [N] for `vff` [m/s] and `aff` [m/s²] (to prime the delay line).
    fn feedforward(&self, vff: f64, aff: f64) -> f64;

    /// The law's model friction F̂ [N] (0 for a law without a friction model).
    fn model_force(&self) -> f64;

    /// The integral term [N].
    fn integral(&self) -> f64;
}

/// A controller of any family member.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Controller {
    /// A plain PID.
    Pid(Pid),
    /// PID + NIASA.
    Niasa(Niasa),
}

/// Runs `$body` with `$c` bound to the concrete law inside a [`Controller`].
#[macro_export]
macro_rules! with_controller {
    ($controller:expr, |$c:ident| $body:expr) => {
        match $controller {
            $crate::control::Controller::Pid($c) => $body,
            $crate::control::Controller::Niasa($c) => $body,
        }
    };
}

/// The concrete law of type `Self` inside a [`Controller`], if it is of that kind.
pub trait FromController: ControlLaw {
    /// Extracts the law.
    fn from_controller(c: &Controller) -> Option<Self>;
}

macro_rules! from_controller {
    ($ty:ty, $arm:ident) => {
        impl FromController for $ty {
            fn from_controller(c: &Controller) -> Option<Self> {
                match c {
                    Controller::$arm(l) => Some(*l),
                    #[allow(unreachable_patterns)]
                    _ => None,
                }
            }
        }
    };
}

from_controller!(Pid, Pid);
from_controller!(Niasa, Niasa);

impl Controller {
    /// A plain PID.
    pub fn pid(pid: Pid) -> Self {
        Controller::Pid(pid)
    }

    /// PID + NIASA with design time constant `tau_d` [s] and model `sigma_hat` [N/m],
    /// `fc_hat` [N], `shape` [-].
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

    /// The base PID, to change (e.g. its feedforward).
    pub fn base_mut(&mut self) -> &mut Pid {
        match self {
            Controller::Pid(p) => p,
            Controller::Niasa(n) => &mut n.pid,
        }
    }
}
