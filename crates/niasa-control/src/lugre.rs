//! LuGre friction (Canudas de Wit, Olsson, Åström and Lischinsky, IEEE TAC 40(3), 1995):
//! niasa-core's `friction/lugre.rs` `advance`, operation for operation.
//!
//! `dz/dt = v - sigma0 |v| z / g(v)`, `g(v) = fc + (fs - fc) exp(-(v/vs)^2)`,
//! `F = sigma0 z + sigma1 dz/dt + sigma2 v`. Over one sample of period `h` the velocity is
//! held at `v = dx/h` and z is integrated exactly (the equation is linear in z then): with the
//! sliding value `z_ss = sgn(v) g(v) / sigma0`, `z ← z_ss + (z - z_ss) exp(-sigma0 |dx| / g)`;
//! the micro-damping uses the sample's mean rate `(z(h) - z(0)) / h`. A sample without motion
//! (`dx == 0`) leaves z and gives `F = sigma0 z`.

use crate::error::{non_negative, positive, InvalidParameter, Result};
use crate::Real;

/// A LuGre model in SI units (as niasa-core's `LuGre`).
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct LuGreModel {
    /// Bristle stiffness `sigma0` [N/m].
    pub sigma0: f64,
    /// Micro-damping `sigma1` [N·s/m].
    pub sigma1: f64,
    /// Viscous friction `sigma2` [N·s/m].
    pub sigma2: f64,
    /// Coulomb level `fc` (N).
    pub fc: f64,
    /// Stiction level `fs` (N), `fs >= fc`.
    pub fs: f64,
    /// Stribeck velocity `vs` [m/s].
    pub vs: f64,
}

/// LuGre model coefficients for one sample period.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
#[repr(C)]
pub struct LuGreParams<T> {
    /// Bristle stiffness `sigma0` [N/m].
    pub sigma0: T,
    /// Micro-damping `sigma1` [N·s/m].
    pub sigma1: T,
    /// Viscous friction `sigma2` [N·s/m].
    pub sigma2: T,
    /// Coulomb level `fc` (N).
    pub fc: T,
    /// Stiction level `fs` (N).
    pub fs: T,
    /// Stribeck velocity `vs` [m/s].
    pub vs: T,
    /// The sample period `h` (s) over which a displacement is held.
    pub period: T,
}

/// LuGre model state.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
#[repr(C)]
pub struct LuGreState<T> {
    /// Bristle deflection z (m).
    pub z: T,
    /// Friction force over the last sample (N).
    pub force: T,
    /// Remembered direction of motion, ±1.
    pub s: T,
}

impl LuGreModel {
    /// Checks the model as niasa-core checks its `LuGre` (the one check of both): `sigma0`,
    /// `fc`, `fs`, `vs` > 0, `sigma1`, `sigma2` >= 0, `fs >= fc`.
    pub fn validate(&self) -> Result<()> {
        positive("sigma0", self.sigma0, "N/m")?;
        non_negative("sigma1", self.sigma1, "N*s/m")?;
        non_negative("sigma2", self.sigma2, "N*s/m")?;
        positive("fc", self.fc, "N")?;
        positive("fs", self.fs, "N")?;
        positive("vs", self.vs, "m/s")?;
        if self.fs < self.fc {
            return Err(InvalidParameter {
                name: "fs",
                value: self.fs,
                unit: "N",
                reason: "the stiction level must be at least fc",
            });
        }
        Ok(())
    }

    /// The coefficients held over `period` (s), rounded to `T`, unchecked
    /// ([`LuGreParams::new`] checks first; niasa-core's plant forms them per substep).
    #[inline(always)]
    pub fn params<T: Real>(&self, period: f64) -> LuGreParams<T> {
        LuGreParams {
            sigma0: T::from_f64(self.sigma0),
            sigma1: T::from_f64(self.sigma1),
            sigma2: T::from_f64(self.sigma2),
            fc: T::from_f64(self.fc),
            fs: T::from_f64(self.fs),
            vs: T::from_f64(self.vs),
            period: T::from_f64(period),
        }
    }
}

impl<T: Real> LuGreParams<T> {
    /// The coefficients of `model` advanced once per `period` (s), validated
    /// ([`LuGreModel::validate`], then `period` > 0) and rounded to `T`.
    pub fn new(model: &LuGreModel, period: f64) -> Result<Self> {
        model.validate()?;
        positive("period", period, "s")?;
        Ok(model.params(period))
    }

    /// A state at rest holding force `f0` (N) (`|f0| <= fs`): `z = f0 / sigma0`, the
    /// remembered direction the sign of `f0`.
    pub fn state(&self, f0: T) -> Result<LuGreState<T>> {
        if !(f0.is_finite() && f0.abs() <= self.fs) {
            return Err(InvalidParameter {
                name: "start.friction_model",
                value: f0.to_f64(),
                unit: "N",
                reason: "initial friction must satisfy |f0| <= fs",
            });
        }
        Ok(LuGreState {
            z: f0 / self.sigma0,
            force: f0,
            s: if f0 < T::ZERO { -T::ONE } else { T::ONE },
        })
    }

    /// `g(v)` (N): the steady sliding friction at velocity `v` [m/s] (the Stribeck curve).
    #[inline(always)]
    pub fn g(&self, v: T) -> T {
        let r = v / self.vs;
        self.fc + (self.fs - self.fc) * (-r * r).exp()
    }

    /// Moves `st` along displacement `dx` (m) held over one period.
    #[inline(always)]
    pub fn advance(&self, st: &mut LuGreState<T>, dx: T) {
        if dx == T::ZERO {
            st.force = self.sigma0 * st.z;
            return;
        }
        let h = self.period;
        let v = dx / h;
        st.s = if dx < T::ZERO { -T::ONE } else { T::ONE };
        let g = self.g(v);
        let z_ss = st.s * g / self.sigma0;
        let z0 = st.z;
        st.z = z_ss + (z0 - z_ss) * (-self.sigma0 * dx.abs() / g).exp();
        st.force = self.sigma0 * st.z + self.sigma1 * (st.z - z0) / h + self.sigma2 * v;
    }

    /// Friction force (N) over the last sample.
    #[inline(always)]
    pub fn force(&self, st: &LuGreState<T>) -> T {
        st.force
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn model() -> LuGreModel {
        LuGreModel {
            sigma0: 8.66e6,
            sigma1: 1000.0,
            sigma2: 0.0,
            fc: 0.64,
            fs: 0.8,
            vs: 1e-3,
        }
    }

    /// Fails if steady sliding does not settle on the Stribeck curve `g(v)` in each direction
    /// (a wrong sliding value, sign or exponent).
    #[test]
    fn sliding_settles_on_the_stribeck_curve() {
        let (v, h) = (0.05, 1.0 / 32000.0);
        let p = LuGreParams::<f64>::new(&model(), h).unwrap();
        let mut st = p.state(0.0).unwrap();
        for _ in 0..200 {
            p.advance(&mut st, v * h);
        }
        assert!((p.force(&st) - p.g(v)).abs() < 1e-9, "{}", p.force(&st));
        for _ in 0..200 {
            p.advance(&mut st, -v * h);
        }
        assert!((p.force(&st) + p.g(v)).abs() < 1e-9);
    }

    /// Fails if a sample without motion changes z, or does not give the bristles' force.
    #[test]
    fn no_motion_keeps_the_deflection() {
        let p = LuGreParams::<f32>::new(&model(), 1.25e-4).unwrap();
        let mut st = p.state(0.3).unwrap();
        p.advance(&mut st, 2e-9);
        let z = st.z;
        p.advance(&mut st, 0.0);
        assert_eq!(st.z, z);
        assert_eq!(st.force, p.sigma0 * z);
    }

    /// Fails if a bad coefficient or start friction is taken, or refused under another name.
    #[test]
    fn refuses_bad_parameters_by_name() {
        let bad = |f: fn(&mut LuGreModel)| {
            let mut m = model();
            f(&mut m);
            LuGreParams::<f64>::new(&m, 1e-4).unwrap_err().name
        };
        assert_eq!(bad(|m| m.sigma0 = 0.0), "sigma0");
        assert_eq!(bad(|m| m.sigma1 = -1.0), "sigma1");
        assert_eq!(bad(|m| m.sigma2 = f64::NAN), "sigma2");
        assert_eq!(bad(|m| m.fs = 0.5), "fs");
        assert_eq!(bad(|m| m.vs = 0.0), "vs");
        let p = LuGreParams::<f64>::new(&model(), 1e-4).unwrap();
        assert_eq!(p.state(0.9).unwrap_err().name, "start.friction_model");
        assert_eq!(
            LuGreParams::<f64>::new(&model(), 0.0).unwrap_err().name,
            "period"
        );
    }
}
