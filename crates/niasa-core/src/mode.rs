//! A structural mode: the two-mass model of a direct-drive stage.
//!
//! The moving mass `M` of the stage splits into a **motor** mass `m_m = (1 - r) M`, which
//! carries the coil and receives the motor force (with the bias force and the force noise,
//! both amplifier effects), and a **load** mass `m_l = r M` (`r` the mass ratio), which
//! carries the table, the encoder scale and the bearings: the encoder measures the load, the
//! friction and the viscous term act on the load. A spring `k` and a damper `c` couple them;
//! the free-free mode has `ω_n² = k / μ` and `c = 2 ζ ω_n μ` with the reduced mass
//! `μ = m_m m_l / M`. Below the mode the stage is the rigid stage of mass `M`.
//!
//! State (here and in the plant): load position `x` \[m\] and velocity `v` \[m/s\], deflection
//! `q = x_m - x` \[m\] and its rate `w` \[m/s\]. The linear part (both masses, spring, damper,
//! viscous term, motor force held over a substep) is discretised exactly per substep
//! ([`ModeDiscretisation`]); the friction acts on the load as in the rigid plant (a half kick
//! before and after each substep's exact flow), see [`crate::plant`].

use nalgebra::DMatrix;

use crate::error::{positive, NiasaError, Result};

/// A structural mode between the motor and the load (SI units).
#[derive(Debug, Clone, Copy, PartialEq)]
#[cfg_attr(
    feature = "serde",
    derive(serde::Deserialize, serde::Serialize),
    serde(tag = "kind")
)]
pub struct Mode {
    /// Free-free natural frequency `ω_n / 2π` \[Hz\].
    pub frequency_hz: f64,
    /// Damping ratio `ζ` \[-\] of the coupling.
    pub damping: f64,
    /// Load mass over the moving mass, `m_l / M` \[-\], in (0, 1).
    pub mass_ratio: f64,
}

impl Mode {
    /// Checks the parameters (any frequency: the discretisation is exact, so a mode above the
    /// servo's Nyquist frequency is simulated as it is, aliasing included).
    pub fn validate(&self) -> Result<()> {
        positive("mode.frequency_hz", self.frequency_hz, "Hz")?;
        crate::error::non_negative("mode.damping", self.damping, "")?;
        if !(self.mass_ratio > 0.0 && self.mass_ratio < 1.0) {
            return Err(NiasaError::InvalidParameter {
                name: "mode.mass_ratio",
                value: self.mass_ratio,
                unit: "",
                reason: "the load's share of the moving mass must lie strictly between 0 and 1",
            });
        }
        if self.damping >= 10.0 {
            return Err(NiasaError::InvalidParameter {
                name: "mode.damping",
                value: self.damping,
                unit: "",
                reason: "must be below 10",
            });
        }
        Ok(())
    }

    /// `(m_m [kg], m_l [kg], k [N/m], c [N·s/m])` for total moving mass `mass` \[kg\].
    pub fn parts(&self, mass: f64) -> (f64, f64, f64, f64) {
        let (ml, mm) = (self.mass_ratio * mass, (1.0 - self.mass_ratio) * mass);
        let mu = mm * ml / mass;
        let w = 2.0 * std::f64::consts::PI * self.frequency_hz;
        (mm, ml, w * w * mu, 2.0 * self.damping * w * mu)
    }

    /// The continuous-time matrix over `[x, v, q, w]` and the motor-force column `1/m_m`
    /// (row `w`), for total mass `mass` \[kg\] and viscous coefficient `viscous` \[N·s/m\] on the
    /// load.
    pub fn continuous(&self, mass: f64, viscous: f64) -> (DMatrix<f64>, f64) {
        let (mm, ml, k, c) = self.parts(mass);
        let mu = mm * ml / mass;
        let mut a = DMatrix::zeros(4, 4);
        a[(0, 1)] = 1.0;
        a[(1, 1)] = -viscous / ml;
        a[(1, 2)] = k / ml;
        a[(1, 3)] = c / ml;
        a[(2, 3)] = 1.0;
        a[(3, 1)] = viscous / ml;
        a[(3, 2)] = -k / mu;
        a[(3, 3)] = -c / mu;
        (a, 1.0 / mm)
    }
}

/// The exact discretisation of the two-mass linear part over one substep of `h` \[s\]:
/// `s' = phi s + gamma u` with `u` \[N\] the motor force held over the substep.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ModeDiscretisation {
    /// State transition over `[x, v, q, w]`.
    pub phi: [[f64; 4]; 4],
    /// Response to a held motor force \[per N\].
    pub gamma: [f64; 4],
    /// `1 / m_l` \[1/kg\]: the friction's kick on the load.
    pub inv_load: f64,
    /// `phi e`, `e = (0, -1, 0, 1)`: the flow of a unit kick on the load.
    pub kick: [f64; 4],
}

impl ModeDiscretisation {
    /// For `mode` on total mass `mass` \[kg\] with viscous coefficient `viscous` \[N·s/m\].
    pub fn new(mode: &Mode, mass: f64, viscous: f64, h: f64) -> Self {
        let (a, b) = mode.continuous(mass, viscous);
        let mut aug = DMatrix::zeros(5, 5);
        aug.view_mut((0, 0), (4, 4)).copy_from(&a);
        aug[(3, 4)] = b;
        let e = crate::linear::expm(&(aug * h));
        let mut phi = [[0.0; 4]; 4];
        let mut gamma = [0.0; 4];
        for r in 0..4 {
            for c in 0..4 {
                phi[r][c] = e[(r, c)];
            }
            gamma[r] = e[(r, 4)];
        }
        Self {
            phi,
            gamma,
            inv_load: 1.0 / (mode.mass_ratio * mass),
            kick: std::array::from_fn(|r| phi[r][3] - phi[r][1]),
        }
    }

    /// `phi s + gamma u` with the load position advanced by its increment (returned second).
    #[inline(always)]
    pub fn flow(&self, s: [f64; 4], u: f64) -> ([f64; 4], f64) {
        self.flow_kicked(s, 0.0, u)
    }

    /// [`ModeDiscretisation::flow`] of `s` after a kick `dv` \[m/s\] of the friction on the
    /// load (`s[1] - dv`, `s[3] + dv`), as `phi s + gamma u + dv (phi e)`: the kick enters last.
    #[inline(always)]
    pub fn flow_kicked(&self, s: [f64; 4], dv: f64, u: f64) -> ([f64; 4], f64) {
        let p = &self.phi;
        let row = |r: usize| {
            (p[r][1] * s[1] + p[r][2] * s[2] + p[r][3] * s[3] + self.gamma[r] * u)
                + self.kick[r] * dv
        };
        // Column 0 of phi is e0 exactly (nothing depends on the position).
        let dx = row(0);
        ([s[0] + dx, row(1), row(2), row(3)], dx)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn free_oscillation_has_the_stated_frequency_and_damping() {
        let mode = Mode {
            frequency_hz: 1200.0,
            damping: 0.02,
            mass_ratio: 0.2,
        };
        mode.validate().unwrap();
        let h = 1.0 / 32000.0;
        let d = ModeDiscretisation::new(&mode, 1.8, 0.0, h);
        // A deflection released from rest: q(t) = q0 e^{-ζωt}(cos ω_d t + ζω/ω_d sin ω_d t).
        let w = 2.0 * std::f64::consts::PI * 1200.0;
        let wd = w * (1.0f64 - 0.02 * 0.02).sqrt();
        let mut s = [0.0, 0.0, 1e-9, 0.0];
        for k in 1..=320 {
            s = d.flow(s, 0.0).0;
            let t = k as f64 * h;
            let q =
                1e-9 * (-0.02 * w * t).exp() * ((wd * t).cos() + 0.02 * w / wd * (wd * t).sin());
            assert!((s[2] - q).abs() < 1e-11 * 1e-9, "{k}: {} vs {q}", s[2]);
        }
        // Momentum is conserved: m_l v + m_m (v + w) stays 0.
        let (mm, ml, _, _) = mode.parts(1.8);
        // (momenta ~ 1e-5 kg·m/s: a relative 1e-11)
        assert!((ml * s[1] + mm * (s[1] + s[3])).abs() < 1e-16);
    }

    #[test]
    fn rejects_bad_parameters_with_names() {
        let bad = Mode {
            frequency_hz: 1200.0,
            damping: 0.02,
            mass_ratio: 1.0,
        };
        assert!(bad
            .validate()
            .unwrap_err()
            .to_string()
            .contains("mass_ratio"));
        let undamped = Mode {
            damping: -0.1,
            mass_ratio: 0.2,
            ..bad
        };
        assert!(undamped
            .validate()
            .unwrap_err()
            .to_string()
            .contains("damping"));
    }
}
