//! The stage: moving mass, friction, amplifier, encoder, noise and the sampling of its drive,
//! plus the embedded default stage after the paper's Aerotech ALS-130H.

use crate::amplifier::Amplifier;
use crate::encoder::Encoder;
use crate::error::{non_negative, positive, NiasaError, Result};
use crate::friction::{Dahl, Friction};
use crate::mode::Mode;

/// Everything that describes a simulated stage and its drive (SI units).
#[derive(Debug, Clone, Copy, PartialEq)]
#[cfg_attr(
    feature = "serde",
    derive(serde::Deserialize, serde::Serialize),
    serde(tag = "kind")
)]
pub struct Stage {
    /// Moving mass \[kg\].
    pub mass: f64,
    /// Bearing friction; `None` is a friction-free (linear) stage.
    pub friction: Option<Friction>,
    /// Servo sample rate \[Hz\].
    pub sample_rate: f64,
    /// Encoder resolution \[m\] (see [`Encoder`]); zero disables quantisation.
    pub encoder_resolution: f64,
    /// Motor force constant \[N/A\] (see [`Amplifier`]).
    pub force_constant: f64,
    /// Peak-current limit \[A\]; commands beyond it saturate.
    pub current_limit: f64,
    /// Current-loop bandwidth \[Hz\]; `None` is an ideal (instantaneous) current loop.
    pub current_bandwidth: Option<f64>,
    /// Plant integration substeps per control period \[-\].
    pub substeps: usize,
    /// Computational delay between measurement and applied output \[control samples\].
    pub delay_samples: usize,
    /// White sensor noise added before quantisation \[m rms\].
    pub sensor_noise: f64,
    /// White force disturbance, constant over each control period \[N rms\].
    pub force_noise: f64,
    /// Constant force acting on the stage, e.g. amplifier offset \[N\].
    pub bias_force: f64,
    /// Viscous damping coefficient \[N·s/m\].
    pub viscous: f64,
    /// Length of travel \[m\]; a position beyond ten travels counts as divergence.
    pub travel: f64,
    /// Structural mode between motor and load; `None` is the rigid stage.
    pub mode: Option<Mode>,
}

/// Default number of plant substeps per control period: the smallest count whose settling
/// times agree within 1 % with four times as many on a 5 mm step of the default stage
/// (see the substep-convergence test in `tests/test_convergence.py`).
pub const DEFAULT_SUBSTEPS: usize = 4;

/// ALS-130H force constant \[N/A\].
///
/// The paper's Fig. 5 shows the loop transmission turning from the rolling regime (drive of
/// 1.25 % of the 10 A peak output and above) to the pre-rolling regime (0.625 % and below). The
/// calibration places the Coulomb level fc = 0.64 N between those fractions of the peak output
/// force, 5.12 N/A < Kf < 10.24 N/A, at the geometric mean of the two drive ratios:
/// Kf = 0.64 N / (10 A · sqrt(0.00625 · 0.0125)) = 7.24 N/A.
///
/// Measured afterwards with `niasa.loop_transmission` (factory PID), the simulated transition is
/// broader than fc alone suggests, because the force reaching the plant is the injection divided
/// by |1 + L|: 2.5 % still rolls (96 Hz crossover), 1.25 % is in between (27 Hz), 0.625 % is
/// pre-rolling (1.2 Hz). Putting 1.25 % fully in the rolling regime would need Kf ≈ 14.5 N/A,
/// which then leaves 0.625 % in between; the value was not re-tuned to match — the reproduction
/// report tabulates the transition against Kf. Kf enters nothing else but the current limit.
pub const ALS130H_FORCE_CONSTANT: f64 = 7.24;

/// ALS-130H sensor noise \[m rms\] (encoder interpolation noise), calibrated once together with
/// [`ALS130H_FORCE_NOISE`] against the paper's in-position noise (Table 3: 0.48–0.50 nm rms,
/// the RMS error over 0.5 s after settling to ±3 nm).
///
/// Calibration (factory PID + NIASA, 5 mm at 1 m/s², 12 seeds): sensor noise 0–0.35 nm and force
/// noise 0–4 mN were scanned against the Table-3 figure and these levels chosen. What the model
/// gives at them is measured by the reproduction report, not remembered here: section 7 reports
/// the Table-3 figure and the noise floor (the RMS error once every controller has settled, the
/// last 0.5 s of a 3 s record) for the paper's four configurations, section 11 both with the
/// noise scaled from 0 to 2 ×; the floor is to be compared with the paper's
/// Table 3 range. The sensor part is the encoder's interpolation noise; the force part models
/// amplifier current noise (1.5 mN ≈ 0.2 mA rms), the real motion that makes micro-reversals.
pub const ALS130H_SENSOR_NOISE: f64 = 0.35e-9;

/// ALS-130H force noise \[N rms per control sample\]; see [`ALS130H_SENSOR_NOISE`].
pub const ALS130H_FORCE_NOISE: f64 = 1.5e-3;

/// The structural mode of the realistic variant of the default stage,
/// [`Stage::als130h_flexible`]: 1.2 kHz, damping ratio 0.02, load 20 % of the moving mass.
///
/// Neither the paper (section 6 models inertia and friction only) nor the manufacturer data
/// available to this project give the ALS-130H's first structural mode; these are the figures
/// issue 22 proposed as typical of a direct-drive stage of this size (a first mode in the low
/// kHz, lightly damped metal structure, encoder on a table that is a minor share of the moving
/// mass). They are an assumption, not a calibration: change them with `Stage(mode=...)`.
pub const ALS130H_FLEXIBLE_MODE: Mode = Mode {
    frequency_hz: 1200.0,
    damping: 0.02,
    mass_ratio: 0.2,
};

impl Stage {
    /// The embedded default stage after the paper's Aerotech ALS-130H (section 6.1):
    /// 1.8 kg moving mass, 8 kHz servo rate, 4 µm / 65536 ≈ 61 pm encoder resolution, 10 A peak
    /// amplifier, 100 mm travel, Dahl friction sigma = 8.66 N/µm and fc = 0.64 N (Table 2,
    /// identification-profile mean), one sample of computational delay, no bias and no viscous
    /// term (the paper models only inertia and friction, section 6.3).
    pub fn als130h() -> Self {
        Self {
            mass: 1.8,
            friction: Some(Friction::Dahl(Dahl {
                sigma: 8.66e6,
                fc: 0.64,
                shape: 1.0,
            })),
            sample_rate: 8000.0,
            encoder_resolution: 4e-6 / 65536.0,
            force_constant: ALS130H_FORCE_CONSTANT,
            current_limit: 10.0,
            current_bandwidth: None,
            substeps: DEFAULT_SUBSTEPS,
            delay_samples: 1,
            sensor_noise: ALS130H_SENSOR_NOISE,
            force_noise: ALS130H_FORCE_NOISE,
            bias_force: 0.0,
            viscous: 0.0,
            travel: 0.1,
            mode: None,
        }
    }

    /// The encoder its fields describe.
    pub fn encoder(&self) -> Encoder {
        Encoder {
            resolution: self.encoder_resolution,
        }
    }

    /// The amplifier its fields describe.
    pub fn amplifier(&self) -> Amplifier {
        Amplifier {
            force_constant: self.force_constant,
            current_limit: self.current_limit,
            current_bandwidth: self.current_bandwidth,
        }
    }

    /// [`Stage::als130h`] with the structural mode [`ALS130H_FLEXIBLE_MODE`].
    pub fn als130h_flexible() -> Self {
        Self {
            mode: Some(ALS130H_FLEXIBLE_MODE),
            ..Self::als130h()
        }
    }

    /// Validates every parameter; the error names the parameter and its unit.
    pub fn validate(&self) -> Result<()> {
        positive("mass", self.mass, "kg")?;
        if let Some(f) = &self.friction {
            f.validate()?;
        }
        positive("sample_rate", self.sample_rate, "Hz")?;
        self.encoder().validate()?;
        self.amplifier().validate()?;
        if self.substeps == 0 || self.substeps > 4096 {
            return Err(NiasaError::InvalidParameter {
                name: "substeps",
                value: self.substeps as f64,
                unit: "",
                reason: "must be an integer in 1..=4096",
            });
        }
        if self.delay_samples > 1000 {
            return Err(NiasaError::InvalidParameter {
                name: "delay_samples",
                value: self.delay_samples as f64,
                unit: "samples",
                reason: "must be an integer in 0..=1000",
            });
        }
        non_negative("sensor_noise", self.sensor_noise, "m")?;
        non_negative("force_noise", self.force_noise, "N")?;
        crate::error::finite("bias_force", self.bias_force, "N")?;
        non_negative("viscous", self.viscous, "N*s/m")?;
        positive("travel", self.travel, "m")?;
        if let Some(mode) = &self.mode {
            mode.validate()?;
        }
        Ok(())
    }

    /// Control period \[s\].
    pub fn period(&self) -> f64 {
        1.0 / self.sample_rate
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn default_stage_is_valid_and_matches_the_paper() {
        let s = Stage::als130h();
        s.validate().unwrap();
        assert!((s.encoder_resolution - 61.035e-12).abs() < 1e-15);
        // Coulomb friction between 0.625 % and 1.25 % of peak output (Fig. 5).
        let ratio = 0.64 / s.amplifier().force_limit();
        assert!(ratio > 0.00625 && ratio < 0.0125);
    }

    #[test]
    fn bad_parameters_are_named() {
        let mut s = Stage::als130h();
        s.mass = 0.0;
        assert!(s.validate().unwrap_err().to_string().contains("mass"));
        let mut s = Stage::als130h();
        s.substeps = 0;
        assert!(s.validate().unwrap_err().to_string().contains("substeps"));
    }
}
