//! The one error type of the crate, and the checks that produce it.
//!
//! Every invalid input names the parameter, its value and its unit; a diverging simulation names
//! the time at which it diverged and the state it reached.

/// Errors raised by niasa-core.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum NiasaError {
    /// A parameter is non-finite or outside its valid range.
    #[error("invalid {name} = {value} {unit}: {reason}")]
    InvalidParameter {
        /// Name of the parameter, as the public API spells it.
        name: &'static str,
        /// The value that was given (SI units).
        value: f64,
        /// The SI unit of the parameter ("" for dimensionless).
        unit: &'static str,
        /// What the parameter must satisfy.
        reason: &'static str,
    },
    /// Two arguments that must agree do not (e.g. array lengths).
    #[error("invalid {name}: {reason}")]
    Inconsistent {
        /// Name of the offending argument.
        name: &'static str,
        /// What is wrong.
        reason: String,
    },
    /// The simulated state became non-finite or left the plausible range.
    #[error(
        "simulation diverged at t = {time} s (sample {sample}): position = {position} m, \
         velocity = {velocity} m/s, control = {control} N; {reason}"
    )]
    Diverged {
        /// Simulated time at which divergence was detected [s].
        time: f64,
        /// Control-sample index at which divergence was detected.
        sample: usize,
        /// Stage position at that time [m].
        position: f64,
        /// Stage velocity at that time [m/s].
        velocity: f64,
        /// Controller output at that time [N].
        control: f64,
        /// Why the state counts as diverged.
        reason: &'static str,
    },
}

/// Result alias of the crate.
pub type Result<T> = std::result::Result<T, NiasaError>;

fn invalid(name: &'static str, value: f64, unit: &'static str, reason: &'static str) -> NiasaError {
    NiasaError::InvalidParameter {
        name,
        value,
        unit,
        reason,
    }
}

/// Checks that `value` is finite.
pub fn finite(name: &'static str, value: f64, unit: &'static str) -> Result<f64> {
    if value.is_finite() {
        Ok(value)
    } else {
        Err(invalid(name, value, unit, "must be finite"))
    }
}

/// Checks that `value` is finite and strictly positive.
pub fn positive(name: &'static str, value: f64, unit: &'static str) -> Result<f64> {
    if value.is_finite() && value > 0.0 {
        Ok(value)
    } else {
        Err(invalid(name, value, unit, "must be finite and > 0"))
    }
}

/// Checks that `value` is finite and not negative.
pub fn non_negative(name: &'static str, value: f64, unit: &'static str) -> Result<f64> {
    if value.is_finite() && value >= 0.0 {
        Ok(value)
    } else {
        Err(invalid(name, value, unit, "must be finite and >= 0"))
    }
}

/// Checks that `value` lies in the closed interval `[lo, hi]`.
pub fn within(
    name: &'static str,
    value: f64,
    unit: &'static str,
    lo: f64,
    hi: f64,
    reason: &'static str,
) -> Result<f64> {
    if value.is_finite() && (lo..=hi).contains(&value) {
        Ok(value)
    } else {
        Err(invalid(name, value, unit, reason))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn messages_name_parameter_and_unit() {
        let e = positive("mass", -1.0, "kg").unwrap_err();
        let text = e.to_string();
        assert!(text.contains("mass") && text.contains("kg") && text.contains("-1"));
        assert!(finite("x", f64::NAN, "m").is_err());
        assert!(non_negative("x", 0.0, "m").is_ok());
        assert!(within("shape", 0.5, "", 0.0, 1.0, "r").is_ok());
        assert!(within("shape", 1.5, "", 0.0, 1.0, "r").is_err());
    }
}
