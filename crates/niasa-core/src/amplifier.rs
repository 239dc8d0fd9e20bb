//! The amplifier: force command \[N\] to coil current \[A\] to motor force \[N\].
//!
//! The controller works in force units so that its gains are those of eq. 2 (N/m, N/(m·s),
//! N·s/m). The amplifier converts the command to a current with the force constant, clips it at
//! the peak-current limit (saturation) and, optionally, lags it through a first-order current
//! loop of bandwidth `current_bandwidth`.

use crate::error::{positive, Result};
use crate::exp::exp;

/// Amplifier parameters.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Amplifier {
    /// Motor force constant \[N/A\].
    pub force_constant: f64,
    /// Peak-current limit \[A\]; commands beyond it saturate.
    pub current_limit: f64,
    /// Current-loop bandwidth \[Hz\]; `None` is an ideal (instantaneous) current loop.
    pub current_bandwidth: Option<f64>,
}

impl Amplifier {
    /// Validates the parameters.
    pub fn validate(&self) -> Result<()> {
        positive("force_constant", self.force_constant, "N/A")?;
        positive("current_limit", self.current_limit, "A")?;
        if let Some(b) = self.current_bandwidth {
            positive("current_bandwidth", b, "Hz")?;
        }
        Ok(())
    }

    /// Largest force the amplifier can produce \[N\].
    pub fn force_limit(&self) -> f64 {
        self.force_constant * self.current_limit
    }

    /// Saturated current command \[A\] for a force command \[N\].
    #[inline(always)]
    pub fn current_command(&self, force: f64, inv_force_constant: f64) -> f64 {
        (force * inv_force_constant).clamp(-self.current_limit, self.current_limit)
    }

    /// Factor by which the current error decays over one substep of `h` seconds
    /// (0 for an ideal current loop).
    pub fn lag_factor(&self, h: f64) -> f64 {
        match self.current_bandwidth {
            Some(b) => exp(-2.0 * std::f64::consts::PI * b * h),
            None => 0.0,
        }
    }
}
