//! Model-based friction feedforward: the PID's output plus an online copy of a friction model.
//!
//! `u[k] = PID[k] + F̂[k]`, where F̂ is the force of a friction model of the family (any
//! member), advanced once per sample by the increment of its drive: the measured position
//! (`Drive::Measured`, `x_m[k] - x_m[k-1]`) or the reference (`Drive::Reference`,
//! `r[k] - r[k-1]`), with the sample period as the duration (for rate-dependent models). The
//! classic model-based compensation the paper argues "relies heavily on model accuracy"
//! (Armstrong-Hélouvry, Dupont, Canudas de Wit, Automatica 30, 1994, section 5.1).
//!
//! The law runs through niasa-control's `friction_feedforward`, which carries every friction
//! model of [`crate::friction`] (Dahl, Maxwell-slip, LuGre, GMS, elastoplastic): one source of
//! truth, the code a drive runs (f32 in the loop and the C ABI). The tests hold the core's
//! former own path, an online copy of the core's friction state, as the reference the port
//! matches bit for bit.

use niasa_control::{
    ElastoplasticModel, FeedforwardDrive, FrictionFeedforwardParams, GmsModel, Loop, LuGreModel,
    PidGains, Real,
};

use super::law_state::refused;
use super::{Compensator, ControlStart, Pid};
use crate::error::Result;
use crate::friction::{Friction, LuGre};

crate::choice::choice! {
    /// What drives the online friction model.
    #[derive(Debug, Clone, Copy, PartialEq, Eq)]
    pub enum Drive for "drive" {
        /// The measured position increments.
        Measured = "measured",
        /// The reference increments.
        Reference = "reference",
    }
}

/// Friction feedforward parameters.
#[derive(Debug, Clone, Copy, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Deserialize))]
pub struct FrictionFeedforward {
    /// The base PID.
    pub pid: Pid,
    /// The friction model copied online.
    pub model: Friction,
    /// What drives it.
    pub drive: Drive,
}

/// niasa-control's LuGre model of `m`.
fn lugre_model(m: &LuGre) -> LuGreModel {
    LuGreModel {
        sigma0: m.sigma0,
        sigma1: m.sigma1,
        sigma2: m.sigma2,
        fc: m.fc,
        fs: m.fs,
        vs: m.vs,
    }
}

impl Compensator for FrictionFeedforward {
    type Law<T: Real> = FrictionFeedforwardParams<T>;

    fn base(&self) -> &Pid {
        &self.pid
    }

    fn check(&self) -> Result<()> {
        self.model.validate()
    }

    fn law<T: Real>(
        &self,
        gains: &PidGains,
        lp: &Loop,
        start: &ControlStart,
    ) -> Result<FrictionFeedforwardParams<T>> {
        // The core's own refusal of the start friction first (its name and value).
        self.model.state(start.friction_model)?;
        let drive = match self.drive {
            Drive::Measured => FeedforwardDrive::Measured,
            Drive::Reference => FeedforwardDrive::Reference,
        };
        match &self.model {
            Friction::Dahl(d) => {
                FrictionFeedforwardParams::dahl(gains, lp, drive, d.sigma, d.fc, d.shape)
            }
            Friction::MaxwellSlip(m) => {
                let (k, f) = (m.stiffness(), m.slip_force());
                FrictionFeedforwardParams::maxwell_slip(gains, lp, drive, k, f)
            }
            Friction::LuGre(m) => {
                FrictionFeedforwardParams::lugre(gains, lp, drive, &lugre_model(m))
            }
            Friction::GeneralizedMaxwellSlip(m) => {
                let model = GmsModel {
                    sigma1: m.sigma1,
                    sigma2: m.sigma2,
                    vs: m.vs,
                    fs_ratio: m.fs_ratio,
                    attraction: m.attraction,
                };
                let elements = (m.elements.stiffness(), m.elements.slip_force());
                FrictionFeedforwardParams::gms(gains, lp, drive, elements, &model)
            }
            Friction::Elastoplastic(m) => {
                let model = ElastoplasticModel {
                    lugre: lugre_model(&m.lugre()),
                    z_ba: m.z_ba,
                };
                FrictionFeedforwardParams::elastoplastic(gains, lp, drive, &model)
            }
        }
        .map_err(refused)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::control::law_state::{control_loop, pid_start, Precision};
    use crate::control::{ControlLaw, ControlState};
    use crate::friction::{
        AnyFrictionState, Dahl, Elastoplastic, GeneralizedMaxwellSlip, MaxwellSlip,
    };
    use niasa_control::{PidCore, PidParams};

    /// The core's own path before the port: an online copy of the core's friction state on
    /// niasa-control's base PID (the reference the port must match bit for bit).
    #[derive(Debug, Clone, Copy)]
    struct CoreState {
        params: PidParams<f64>,
        core: PidCore<f64>,
        model: AnyFrictionState,
        drive: Drive,
        period: f64,
        prev_measured: f64,
        prev_reference: f64,
    }

    impl CoreState {
        fn step(&mut self, reference: f64, vff: f64, aff: f64, sff: f64, measured: f64) -> f64 {
            let dx = match self.drive {
                Drive::Measured => measured - self.prev_measured,
                Drive::Reference if self.prev_reference.is_nan() => 0.0,
                Drive::Reference => reference - self.prev_reference,
            };
            self.prev_measured = measured;
            self.prev_reference = reference;
            self.model.advance(dx, self.period);
            let (p, e) = (&self.params, reference - measured);
            p.step(&mut self.core, e, p.ki_t, vff, aff, sff) + self.model.force()
        }

        fn model_force(&self) -> f64 {
            self.model.force()
        }

        fn integral(&self) -> f64 {
            self.core.integral
        }
    }

    fn pid() -> Pid {
        Pid {
            kp: 2e5,
            ki: 4e7,
            kd: 300.0,
            derivative_cutoff: Some(2000.0),
            kvff: 5.0,
            kaff: 1.8,
            ksff: 1e-9,
            feedforward_timing: Default::default(),
        }
    }

    fn start(precision: Precision) -> ControlStart {
        ControlStart {
            reference: 1e-6,
            measured: 1e-6,
            resolution: 1e-9,
            friction_model: 0.1,
            integral: 0.05,
            precision,
            ..ControlStart::default()
        }
    }

    /// The core's own path for `ff`, whatever its model (the path before the port).
    fn core_path(ff: &FrictionFeedforward, period: f64, limit: f64) -> CoreState {
        let s = start(Precision::F64);
        let lp = control_loop(period, limit, s.resolution);
        let params = PidParams::new(&ff.pid.gains(), &lp)
            .and_then(|p| p.snap(ff.pid.ksff))
            .unwrap();
        CoreState {
            core: pid_start(&params, &s).unwrap(),
            params,
            model: ff.model.state(s.friction_model).unwrap(),
            drive: ff.drive,
            period,
            prev_measured: s.measured,
            prev_reference: f64::NAN,
        }
    }

    /// A move of 600 samples: the reference ramps out and back, the reading follows it with a
    /// lag and an encoder's noise, in whole counts of 1 nm.
    fn inputs() -> Vec<[f64; 5]> {
        let mut seed = 0x2545_f491_4f6c_dd1du64;
        (0..600)
            .map(|k| {
                seed ^= seed << 13;
                seed ^= seed >> 7;
                seed ^= seed << 17;
                let t = k as f64 / 600.0;
                let r = 1e-6 + 2e-6 * (std::f64::consts::PI * t).sin();
                let noise = (seed % 7) as f64 - 3.0;
                let x = ((r - 3e-8 * (1.0 - t)) / 1e-9).round() * 1e-9 + noise * 1e-9;
                [r, 1e-3 * (1.0 - 2.0 * t), 0.02 * t, 1e3, x]
            })
            .collect()
    }

    fn models() -> [Friction; 6] {
        let dahl = Dahl::new(4e6, 0.6, 1.0).unwrap();
        let gms = GeneralizedMaxwellSlip::matching(&dahl, 8, 3e3, 0.5, 1e-3, 1.3, 600.0);
        let ep = |fs| Elastoplastic::new(8.66e6, 4e3, 0.5, 0.6, fs, 1e-3, 3e-8).unwrap();
        [
            Friction::Dahl(dahl),
            Friction::MaxwellSlip(MaxwellSlip::matching(&dahl, 8).unwrap()),
            Friction::LuGre(LuGre::new(8.66e6, 4e3, 0.5, 0.6, 0.8, 1e-3).unwrap()),
            Friction::GeneralizedMaxwellSlip(gms.unwrap()),
            // A Stribeck curve (a transition per velocity) and a flat one (fs == fc).
            Friction::Elastoplastic(ep(0.8)),
            Friction::Elastoplastic(ep(0.6)),
        ]
    }

    /// Fails if the port differs from the core's own path in any bit of any command, model
    /// friction or integral, for Dahl (shapes 1 and 1.5), Maxwell-slip, LuGre, GMS and
    /// elastoplastic (Stribeck and flat) on both drives (an increment formed otherwise, the
    /// first reference sample, the model's start, the snap feedforward, the period, an
    /// exponential, a sample without motion, GMS's sticking and slipping elements and their
    /// reset at a reversal, the elastoplastic transition's implicit steps).
    #[test]
    fn the_port_is_the_cores_own_path_bit_for_bit() {
        let shaped = Friction::Dahl(Dahl::new(4e6, 0.6, 1.5).unwrap());
        let [dahl, slip, lugre, gms, ep, flat] = models();
        for model in [dahl, shaped, slip, lugre, gms, ep, flat] {
            for drive in [Drive::Measured, Drive::Reference] {
                let ff = FrictionFeedforward {
                    pid: pid(),
                    model,
                    drive,
                };
                let mut port = ff.start(1.25e-4, 8.0, &start(Precision::F64)).unwrap();
                let mut own = core_path(&ff, 1.25e-4, 8.0);
                for (k, &[r, v, a, s, x]) in inputs().iter().enumerate() {
                    let (u, w) = (port.step(r, v, a, s, x), own.step(r, v, a, s, x));
                    let what = format!("{} {drive:?} sample {k}", model.kind());
                    assert_eq!(u.to_bits(), w.to_bits(), "{what}");
                    assert_eq!(port.model_force().to_bits(), own.model_force().to_bits());
                    assert_eq!(port.integral().to_bits(), own.integral().to_bits());
                }
                assert_ne!(own.model_force(), 0.1, "the record moves the model");
            }
        }
    }

    /// Fails if the f32 build is not the one that runs, or strays from f64 by more than 1 %
    /// of the largest command on the same inputs. LuGre, GMS and elastoplastic on the reference
    /// drive get a reference in whole counts: f32 takes the reference in counts, and their
    /// micro-damping
    /// `sigma1 Δz / h` turns the rounding of a sub-count reference into a force (one count
    /// per sample is 32 mN at sigma1 = 4e3 N·s/m, 1 nm and 8 kHz): on this record's sub-count
    /// reference f32 strays 55 mN of a 0.91 N peak (6 %), a difference of inputs, not of
    /// arithmetic; on whole counts it is within the 1 %.
    #[test]
    fn f32_runs_the_port_in_counts_and_stays_close() {
        for model in models() {
            for drive in [Drive::Measured, Drive::Reference] {
                let ff = FrictionFeedforward {
                    pid: pid(),
                    model,
                    drive,
                };
                let mut a = ff.start(1.25e-4, 8.0, &start(Precision::F64)).unwrap();
                let mut b = ff.start(1.25e-4, 8.0, &start(Precision::F32)).unwrap();
                let (mut peak, mut worst, mut differ) = (0.0f64, 0.0f64, false);
                let damped = matches!(
                    model,
                    Friction::LuGre(_)
                        | Friction::GeneralizedMaxwellSlip(_)
                        | Friction::Elastoplastic(_)
                );
                let whole = damped && drive == Drive::Reference;
                for &[r, v, acc, s, x] in &inputs() {
                    let r = if whole { (r / 1e-9).round() * 1e-9 } else { r };
                    let (u, w) = (a.step(r, v, acc, s, x), b.step(r, v, acc, s, x));
                    peak = peak.max(u.abs());
                    worst = worst.max((u - w).abs());
                    differ |= u != w;
                }
                assert!(differ, "{model:?} {drive:?}: f32 ran f64");
                assert!(
                    worst <= 0.01 * peak,
                    "{model:?} {drive:?}: {worst} of {peak} N"
                );
            }
        }
    }
}
