//! # niasa-core
//!
//! Simulation of a precision linear stage under digital servo control — moving mass, Dahl
//! pre-rolling friction, amplifier, encoder quantisation and noise — at the drive's sample rate,
//! with the PID of the paper's eq. 2 and the Nonlinear Integral Action Settling Algorithm
//! (NIASA, eq. 4) of Bucci, Vipperman, Cole and Ludwick, "Evaluation of a servo settling
//! algorithm". Pure Rust, SI units everywhere (m, s, N, A, N/m).
//!
//! Data flows one way: [`profile`] (reference) → [`control`] → [`amplifier`] → [`plant`]
//! (with [`friction`]) → [`encoder`] → controller, driven by [`sim`] and recorded in a
//! [`trace`]; [`metrics`] read the trace. A [`chain`] runs many steps back to back in one loop
//! and keeps only their metrics: the unit of a Monte-Carlo campaign.
#![warn(missing_docs)]

pub mod amplifier;
pub mod chain;
mod choice;
pub mod control;
pub mod encoder;
pub mod error;
pub use niasa_control::exp;
pub mod family;
pub mod friction;
pub mod linear;
pub mod metrics;
pub mod mode;
mod noise;
pub mod plant;
pub mod profile;
pub mod sim;
pub mod simd;
pub mod stage;
pub mod trace;
pub mod truncated_normal;

pub use chain::{run_chain, run_chains, Chain, ChainSettings, ChainStep, StepMove};
pub use control::{Controller, FeedforwardTiming, Niasa, Pid};
pub use error::{NiasaError, Result};
pub use friction::{Dahl, Elastoplastic, Friction, GeneralizedMaxwellSlip, LuGre, MaxwellSlip};
pub use metrics::{MetricSettings, StepMetrics};
pub use mode::Mode;
pub use profile::{DecayingSine, PointToPoint, Reference};
pub use sim::{simulate, Start};
pub use stage::Stage;
pub use trace::Trace;
pub use truncated_normal::TruncatedNormal;
