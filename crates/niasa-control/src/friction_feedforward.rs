//! Model-based friction feedforward: the PID's output plus an online copy of a friction model,
//! `u[k] = PID[k] + F̂[k]` (niasa-core's `control/friction_feedforward.rs`, operation for
//! operation, for the models this crate carries: Dahl, Maxwell-slip, LuGre, GMS and
//! elastoplastic).
//!
//! The model is advanced once per sample by the increment of its drive, before the PID:
//! [`FeedforwardDrive::Measured`], the measured increment `x_m[k] - x_m[k-1]` (the sensor's);
//! [`FeedforwardDrive::Reference`], the reference increment `r[k] - r[k-1]` (0 at the first
//! sample), formed in integer counts when the reference comes in counts. Dahl and Maxwell-slip
//! are rate-independent; LuGre, GMS and elastoplastic hold the increment over the sample period
//! (its velocity).

use crate::dahl::{DahlParams, DahlState};
use crate::elastoplastic::{ElastoplasticModel, ElastoplasticParams, ElastoplasticState};
use crate::error::Result;
use crate::gms::{GmsModel, GmsParams, GmsState};
use crate::input::{Measurement, Sensor};
use crate::lugre::{LuGreModel, LuGreParams, LuGreState};
use crate::maxwell_slip::{MaxwellSlipParams, MaxwellSlipState};
use crate::pid::{Loop, PidCore, PidGains, PidParams};
use crate::{Law, Real, Start};

/// The friction model friction feedforward carries (the fields of
/// [`FrictionFeedforwardParams`] it reads). A `uint32_t` in C (not a C enum, whose size the
/// ARM EABI's short enums change), so that the struct's layout is the same on the host and
/// on a drive.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
#[repr(u32)]
pub enum FeedforwardModel {
    /// Dahl (`dahl`).
    #[default]
    Dahl = 0,
    /// Maxwell-slip (`maxwell_slip`).
    MaxwellSlip = 1,
    /// LuGre (`lugre`).
    LuGre = 2,
    /// Generalized Maxwell-slip (`gms`).
    Gms = 3,
    /// Elastoplastic (`elastoplastic`).
    Elastoplastic = 4,
}

/// What advances the model (a `uint32_t` in C, as [`FeedforwardModel`]).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
#[repr(u32)]
pub enum FeedforwardDrive {
    /// The measured position increments.
    #[default]
    Measured = 0,
    /// The reference increments.
    Reference = 1,
}

// Four bytes on every target (the no_std build for thumbv7em-none-eabihf fails otherwise).
const _: () = assert!(
    core::mem::size_of::<FeedforwardModel>() == 4 && core::mem::size_of::<FeedforwardDrive>() == 4
);

/// Friction feedforward coefficients.
#[derive(Debug, Clone, Copy, PartialEq)]
#[repr(C)]
pub struct FrictionFeedforwardParams<T> {
    /// The base PID.
    pub pid: PidParams<T>,
    /// Which model runs (the others' fields are unused).
    pub model: FeedforwardModel,
    /// What advances it.
    pub drive: FeedforwardDrive,
    /// The Dahl model ([`FeedforwardModel::Dahl`]).
    pub dahl: DahlParams<T>,
    /// The Maxwell-slip model ([`FeedforwardModel::MaxwellSlip`]).
    pub maxwell_slip: MaxwellSlipParams<T>,
    /// The LuGre model ([`FeedforwardModel::LuGre`]).
    pub lugre: LuGreParams<T>,
    /// The GMS model ([`FeedforwardModel::Gms`]).
    pub gms: GmsParams<T>,
    /// The elastoplastic model ([`FeedforwardModel::Elastoplastic`]).
    pub elastoplastic: ElastoplasticParams<T>,
}

/// Friction feedforward state.
#[derive(Debug, Clone, Copy, PartialEq)]
#[repr(C)]
pub struct FrictionFeedforwardState<T> {
    /// The encoder's memory.
    pub sensor: Sensor<T>,
    /// The PID's state.
    pub pid: PidCore<T>,
    /// The Dahl model's state ([`FeedforwardModel::Dahl`]).
    pub dahl: DahlState<T>,
    /// The Maxwell-slip model's state ([`FeedforwardModel::MaxwellSlip`]).
    pub maxwell_slip: MaxwellSlipState<T>,
    /// The LuGre model's state ([`FeedforwardModel::LuGre`]).
    pub lugre: LuGreState<T>,
    /// The GMS model's state ([`FeedforwardModel::Gms`]).
    pub gms: GmsState<T>,
    /// The elastoplastic model's state ([`FeedforwardModel::Elastoplastic`]).
    pub elastoplastic: ElastoplasticState<T>,
    /// The previous sample's reference (m, or counts for a counts reference; widened to f64,
    /// exact) for the reference drive; NaN before the first sample.
    pub prev_reference: f64,
}

impl<T: Real> Default for FrictionFeedforwardParams<T> {
    fn default() -> Self {
        Self {
            pid: PidParams::default(),
            model: FeedforwardModel::default(),
            drive: FeedforwardDrive::default(),
            dahl: DahlParams::default(),
            maxwell_slip: MaxwellSlipParams::default(),
            lugre: LuGreParams::default(),
            gms: GmsParams::default(),
            elastoplastic: ElastoplasticParams::default(),
        }
    }
}

impl<T: Real> Default for FrictionFeedforwardState<T> {
    fn default() -> Self {
        Self {
            sensor: Sensor::default(),
            pid: PidCore::default(),
            dahl: DahlState::default(),
            maxwell_slip: MaxwellSlipState::default(),
            lugre: LuGreState::default(),
            gms: GmsState::default(),
            elastoplastic: ElastoplasticState::default(),
            prev_reference: f64::NAN,
        }
    }
}

impl<T: Real> FrictionFeedforwardParams<T> {
    /// Feedforward of a Dahl model of stiffness `sigma` [N/m] (0: no model), Coulomb level
    /// `fc` (N) and shape `shape` [-], on `drive`.
    pub fn dahl(
        gains: &PidGains,
        lp: &Loop,
        drive: FeedforwardDrive,
        sigma: f64,
        fc: f64,
        shape: f64,
    ) -> Result<Self> {
        Ok(Self {
            pid: PidParams::new(gains, lp)?,
            model: FeedforwardModel::Dahl,
            drive,
            dahl: DahlParams::named(("sigma", sigma), ("fc", fc), shape)?,
            ..Self::default()
        })
    }

    /// Feedforward of a Maxwell-slip model of elements `stiffness` [N/m] and `slip_force` (N)
    /// (1 to 32 of each, all > 0), on `drive`.
    pub fn maxwell_slip(
        gains: &PidGains,
        lp: &Loop,
        drive: FeedforwardDrive,
        stiffness: &[f64],
        slip_force: &[f64],
    ) -> Result<Self> {
        Ok(Self {
            pid: PidParams::new(gains, lp)?,
            model: FeedforwardModel::MaxwellSlip,
            drive,
            maxwell_slip: MaxwellSlipParams::new(stiffness, slip_force)?,
            ..Self::default()
        })
    }

    /// Feedforward of a LuGre model `model` (SI), advanced over the loop's period, on `drive`.
    pub fn lugre(
        gains: &PidGains,
        lp: &Loop,
        drive: FeedforwardDrive,
        model: &LuGreModel,
    ) -> Result<Self> {
        Ok(Self {
            pid: PidParams::new(gains, lp)?,
            model: FeedforwardModel::LuGre,
            drive,
            lugre: LuGreParams::new(model, lp.period)?,
            ..Self::default()
        })
    }

    /// Feedforward of a GMS model of elements `stiffness` [N/m] and Coulomb slip forces
    /// `slip_force` (N) (1 to 32 of each, all > 0) with rate law `model` (SI), advanced over
    /// the loop's period, on `drive`.
    pub fn gms(
        gains: &PidGains,
        lp: &Loop,
        drive: FeedforwardDrive,
        (stiffness, slip_force): (&[f64], &[f64]),
        model: &GmsModel,
    ) -> Result<Self> {
        Ok(Self {
            pid: PidParams::new(gains, lp)?,
            model: FeedforwardModel::Gms,
            drive,
            gms: GmsParams::new(stiffness, slip_force, model, lp.period)?,
            ..Self::default()
        })
    }

    /// Feedforward of an elastoplastic model `model` (SI), advanced over the loop's period, on
    /// `drive`.
    pub fn elastoplastic(
        gains: &PidGains,
        lp: &Loop,
        drive: FeedforwardDrive,
        model: &ElastoplasticModel,
    ) -> Result<Self> {
        Ok(Self {
            pid: PidParams::new(gains, lp)?,
            model: FeedforwardModel::Elastoplastic,
            drive,
            elastoplastic: ElastoplasticParams::new(model, lp.period)?,
            ..Self::default()
        })
    }

    /// The model friction F̂ (N) of `state`.
    #[inline(always)]
    pub fn model_force(&self, state: &FrictionFeedforwardState<T>) -> T {
        match self.model {
            FeedforwardModel::Dahl => self.dahl.force(&state.dahl),
            FeedforwardModel::MaxwellSlip => self.maxwell_slip.force(&state.maxwell_slip),
            FeedforwardModel::LuGre => self.lugre.force(&state.lugre),
            FeedforwardModel::Gms => self.gms.force(&state.gms),
            FeedforwardModel::Elastoplastic => self.elastoplastic.force(&state.elastoplastic),
        }
    }

    /// This sample's drive increment (m) for measurement `m`; remembers the reference.
    #[inline(always)]
    fn increment(&self, s: &mut FrictionFeedforwardState<T>, m: &Measurement<T>) -> T {
        let prev = s.prev_reference;
        s.prev_reference = m.reference_key;
        match self.drive {
            FeedforwardDrive::Measured => m.step,
            FeedforwardDrive::Reference if prev.is_nan() => T::ZERO,
            // Whole counts (|r| < 2^53: the key is exact), differenced in integers.
            FeedforwardDrive::Reference if m.in_counts => {
                let d = (m.reference_key as i64).wrapping_sub(prev as i64);
                T::from_i64(d) * self.pid.resolution
            }
            FeedforwardDrive::Reference => T::from_f64(m.reference_key) - T::from_f64(prev),
        }
    }
}

impl<T: Real> Law<T> for FrictionFeedforwardParams<T> {
    law_parts!(FrictionFeedforwardState);

    fn start(&self, start: &Start<T>) -> Result<FrictionFeedforwardState<T>> {
        start.validate()?;
        let mut st = FrictionFeedforwardState {
            sensor: start.sensor(self.pid.resolution),
            pid: self.pid.core(start),
            ..FrictionFeedforwardState::default()
        };
        match self.model {
            FeedforwardModel::Dahl => st.dahl = self.dahl.state(start.friction_model)?,
            FeedforwardModel::MaxwellSlip => {
                st.maxwell_slip = self.maxwell_slip.state(start.friction_model)?
            }
            FeedforwardModel::LuGre => st.lugre = self.lugre.state(start.friction_model)?,
            FeedforwardModel::Gms => st.gms = self.gms.state(start.friction_model)?,
            FeedforwardModel::Elastoplastic => {
                st.elastoplastic = self.elastoplastic.state(start.friction_model)?
            }
        }
        Ok(st)
    }

    #[inline(always)]
    fn model_force(&self, state: &FrictionFeedforwardState<T>) -> T {
        FrictionFeedforwardParams::model_force(self, state)
    }

    #[inline(always)]
    fn step(
        &self,
        s: &mut FrictionFeedforwardState<T>,
        m: &Measurement<T>,
        vff: T,
        aff: T,
        sff: T,
    ) -> T {
        let dx = self.increment(s, m);
        match self.model {
            FeedforwardModel::Dahl => self.dahl.move_by(&mut s.dahl, dx),
            FeedforwardModel::MaxwellSlip => self.maxwell_slip.advance(&mut s.maxwell_slip, dx),
            FeedforwardModel::LuGre => self.lugre.advance(&mut s.lugre, dx),
            FeedforwardModel::Gms => self.gms.advance(&mut s.gms, dx),
            FeedforwardModel::Elastoplastic => self.elastoplastic.advance(&mut s.elastoplastic, dx),
        }
        let e = m.error;
        self.pid.step(&mut s.pid, e, self.pid.ki_t, vff, aff, sff) + self.model_force(s)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::input::Reference;

    fn lp() -> Loop {
        Loop {
            period: 1.25e-4,
            force_limit: 10.0,
            resolution: 1e-9,
        }
    }

    fn gains() -> PidGains {
        PidGains {
            kp: 1e5,
            ki: 1e7,
            kd: 100.0,
            derivative_cutoff: 0.0,
            kvff: 0.0,
            kaff: 0.0,
        }
    }

    /// Fails if the reference drive differences the reference in anything but whole counts
    /// (a counts reference) or moves the model at the first sample: the counts and the metre
    /// forms must drive the model alike on whole-count references.
    #[test]
    fn the_reference_drive_moves_the_model_by_the_reference_increments() {
        let law = FrictionFeedforwardParams::<f64>::dahl(
            &gains(),
            &lp(),
            FeedforwardDrive::Reference,
            4e6,
            0.6,
            1.0,
        )
        .unwrap();
        let mut a = law.start(&Start::at_rest(Reference::Counts(5), 0)).unwrap();
        let mut b = law
            .start(&Start::at_rest(Reference::Meters(5e-9), 0))
            .unwrap();
        let refs = [5i64, 5, 25, 40, 40, 30];
        let mut forces = [0.0; 6];
        for (k, &r) in refs.iter().enumerate() {
            let u = crate::update(&law, &mut a, Reference::Counts(r), 0, 0.0, 0.0);
            let v = crate::update(
                &law,
                &mut b,
                Reference::Meters(r as f64 * 1e-9),
                0,
                0.0,
                0.0,
            );
            forces[k] = law.model_force(&a);
            assert!((u - v).abs() <= 1e-9 * u.abs().max(1.0), "{k}: {u} vs {v}");
        }
        assert_eq!(forces[0], 0.0, "the first sample does not move the model");
        assert_eq!(forces[1], 0.0, "a constant reference does not move it");
        assert!(forces[2] > 0.0 && forces[3] > forces[2] && forces[5] < forces[4]);
    }

    /// Fails if the Maxwell-slip form does not carry the same model as the friction observer
    /// with gain 0 on the measured drive (the core's identity of the two laws).
    #[test]
    fn maxwell_slip_on_the_measured_drive_is_the_observer_with_gain_zero() {
        let (k, f) = ([3e6, 1e6], [0.3, 0.2]);
        let ff = FrictionFeedforwardParams::<f32>::maxwell_slip(
            &gains(),
            &lp(),
            FeedforwardDrive::Measured,
            &k,
            &f,
        )
        .unwrap();
        let ob = crate::FrictionObserverParams::<f32>::new(&gains(), &lp(), &k, &f, 0.0).unwrap();
        let start = Start::at_rest(Reference::Counts(0), 0);
        let (mut a, mut b) = (ff.start(&start).unwrap(), ob.start(&start).unwrap());
        for (j, c) in [0i64, 40, 300, 250, -100, -90].into_iter().enumerate() {
            let r = Reference::Counts(100 * j as i64);
            let u = crate::update(&ff, &mut a, r, c, 0.0, 0.0);
            let v = crate::update(&ob, &mut b, r, c, 0.0, 0.0);
            assert_eq!(u.to_bits(), v.to_bits(), "sample {j}");
        }
    }
}
