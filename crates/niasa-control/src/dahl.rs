//! NIASA's Dahl friction model (paper eq. 3), integrated exactly over displacement: niasa-core's
//! `friction/dahl.rs`, operation for operation.
//!
//! State `(s, y)`: remembered direction `s = ±1` and `y = 1 - s F/fc` in `[0, 2]`; force
//! `F = s fc (1 - y)`. Along a displacement `d` in direction `s`: `y ← y exp(-sigma d/fc)` for
//! shape 1, `y ← (y^(1-i) - (1-i) sigma d/fc)^(1/(1-i))` otherwise; a reversal maps
//! `y → 2 - y`.

use crate::error::{non_negative, positive, InvalidParameter, Result};
use crate::Real;

/// Dahl model parameters (with the per-update constant `rate`).
#[derive(Debug, Clone, Copy, PartialEq, Default)]
#[repr(C)]
pub struct DahlParams<T> {
    /// Pre-rolling stiffness sigma [N/m].
    pub sigma: T,
    /// Coulomb level fc (N).
    pub fc: T,
    /// Shape factor i [-].
    pub shape: T,
    /// `sigma / fc` [1/m].
    pub rate: T,
    /// Whether `shape == 1` (the exponential closed form).
    pub unit_shape: bool,
}

/// Dahl model state.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
#[repr(C)]
pub struct DahlState<T> {
    /// Remembered direction of motion, ±1.
    pub s: T,
    /// `1 - s F/fc`, in `[0, 2]`.
    pub y: T,
}

impl<T: Real> DahlParams<T> {
    /// The model `sigma` [N/m] (0: no model), `fc` (N) > 0, `shape` [-] > 0, computed in f64
    /// and rounded to `T`. Names as NIASA spells them (`sigma_hat`, `fc_hat`).
    pub fn new(sigma: f64, fc: f64, shape: f64) -> Result<Self> {
        Self::named(("sigma_hat", sigma), ("fc_hat", fc), shape)
    }

    /// [`DahlParams::new`] with the stiffness [N/m] and the Coulomb level (N) named as the
    /// law that carries the model names them (friction feedforward's model: `sigma`, `fc`).
    pub fn named(
        (sigma_name, sigma): (&'static str, f64),
        (fc_name, fc): (&'static str, f64),
        shape: f64,
    ) -> Result<Self> {
        non_negative(sigma_name, sigma, "N/m")?;
        positive(fc_name, fc, "N")?;
        positive("shape", shape, "")?;
        Ok(Self {
            sigma: T::from_f64(sigma),
            fc: T::from_f64(fc),
            shape: T::from_f64(shape),
            rate: T::from_f64(sigma / fc),
            unit_shape: shape == 1.0,
        })
    }

    /// A state holding force `f0` (N) (|f0| ≤ fc), its direction the sign of `f0`.
    pub fn state(&self, f0: T) -> Result<DahlState<T>> {
        if !(f0.is_finite() && f0.abs() <= self.fc) {
            return Err(InvalidParameter {
                name: "start.friction_model",
                value: f64::NAN,
                unit: "N",
                reason: "initial friction must satisfy |f0| <= fc_hat",
            });
        }
        let s = if f0 < T::ZERO { -T::ONE } else { T::ONE };
        Ok(DahlState {
            s,
            y: T::ONE - s * f0 / self.fc,
        })
    }

    /// Moves `st` along displacement `dx` (m); `dx == 0` keeps the remembered direction.
    #[inline(always)]
    pub fn move_by(&self, st: &mut DahlState<T>, dx: T) {
        if dx * st.s < T::ZERO {
            st.s = -st.s;
            st.y = T::TWO - st.y;
        }
        let d = dx.abs();
        if self.rate == T::ZERO {
            // A zero-stiffness model: exp(-0·d) = 1, nothing moves.
        } else if self.unit_shape {
            st.y = st.y * (-self.rate * d).exp();
        } else {
            st.y = self.shaped_relax(st.y, self.rate * d);
        }
    }

    /// Exact solution of `dy/du = -y^i` over `u >= 0` for `i != 1`.
    fn shaped_relax(&self, y: T, u: T) -> T {
        let e = T::ONE - self.shape;
        let base = y.powf(e) - e * u;
        if self.shape < T::ONE && base <= T::ZERO {
            T::ZERO
        } else {
            base.powf(T::ONE / e)
        }
    }

    /// Friction force (N).
    #[inline(always)]
    pub fn force(&self, st: &DahlState<T>) -> T {
        st.s * self.fc * (T::ONE - st.y)
    }

    /// Slope `dF/dx` [N/m] for continued motion in the remembered direction.
    #[inline(always)]
    pub fn slope(&self, st: &DahlState<T>) -> T {
        if self.unit_shape {
            self.sigma * st.y
        } else {
            self.sigma * st.y.powf(self.shape)
        }
    }
}
