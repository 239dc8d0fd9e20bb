//! The one error of the crate: a parameter out of its domain.

/// A parameter out of its domain: its name (as the simulator spells it), value, unit and the
/// rule.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct InvalidParameter {
    /// The parameter's name.
    pub name: &'static str,
    /// The value refused (NaN where the rule is about more than one value).
    pub value: f64,
    /// Its unit.
    pub unit: &'static str,
    /// The rule it breaks.
    pub reason: &'static str,
}

/// Result of a parameter check.
pub type Result<T> = core::result::Result<T, InvalidParameter>;

/// `value` if finite and `rule` holds for it, else the error naming `name` [`unit`] and
/// `reason`: the one number check the others are.
fn checked(
    name: &'static str,
    value: f64,
    unit: &'static str,
    rule: fn(f64) -> bool,
    reason: &'static str,
) -> Result<f64> {
    if value.is_finite() && rule(value) {
        Ok(value)
    } else {
        Err(InvalidParameter {
            name,
            value,
            unit,
            reason,
        })
    }
}

/// `value` if finite, else the error naming `name` [`unit`].
pub fn finite(name: &'static str, value: f64, unit: &'static str) -> Result<f64> {
    checked(name, value, unit, |_| true, "must be finite")
}

/// `value` if finite and > 0, else the error naming `name` [`unit`].
pub fn positive(name: &'static str, value: f64, unit: &'static str) -> Result<f64> {
    checked(name, value, unit, |x| x > 0.0, "must be finite and > 0")
}

/// `value` if finite and >= 0, else the error naming `name` [`unit`].
pub fn non_negative(name: &'static str, value: f64, unit: &'static str) -> Result<f64> {
    checked(name, value, unit, |x| x >= 0.0, "must be finite and >= 0")
}

/// `x` control samples (already rounded, ≥ 0) as a count, or the error naming the duration
/// `name` = `seconds` (s) that needs them: a count is at most 2^32 − 1 samples.
pub fn samples(name: &'static str, seconds: f64, x: f64) -> Result<u32> {
    if x > u32::MAX as f64 {
        return Err(InvalidParameter {
            name,
            value: seconds,
            unit: "s",
            reason: "must be at most 2^32 - 1 samples",
        });
    }
    Ok(x as u32)
}
