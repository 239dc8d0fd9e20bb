//! The one error type of the crate, and the checks that produce it.
//!
//! Every invalid input names the parameter, its value and its unit; a diverging simulation names
//! the time at which it diverged and the state it reached.

/// Errors raised by niasa-core.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum NiasaError {
    /// A parameter is non-finite or outside its valid range.
    #[error("invalid {name} = {}: {reason}", quantity(format!("{value}"), unit))]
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
        /// Simulated time at which divergence was detected \[s\].
        time: f64,
        /// Control-sample index at which divergence was detected.
        sample: usize,
        /// Stage position at that time \[m\].
        position: f64,
        /// Stage velocity at that time \[m/s\].
        velocity: f64,
        /// Controller output at that time \[N\].
        control: f64,
        /// Why the state counts as diverged.
        reason: &'static str,
    },
    /// An argument asks for more samples than any record may hold ([`MAX_SAMPLES`]).
    #[error(
        "invalid {name} = {}: it needs {samples:.4e} samples ({}), more than the \
         limit of {MAX_SAMPLES} samples per record",
        quantity(number_text(*value), unit),
        bytes_text(*samples * (*channels as f64) * 8.0)
    )]
    TooLarge {
        /// Name of the argument that sets the size, as the public API spells it.
        name: &'static str,
        /// The value that was given (SI units).
        value: f64,
        /// The SI unit of the argument.
        unit: &'static str,
        /// Samples it asks for (may be infinite).
        samples: f64,
        /// Buffers of 8-byte values sized by it.
        channels: usize,
    },
    /// The allocator refused a buffer within the limits.
    #[error("out of memory: {samples} samples of {name} ({}) could not be allocated", bytes_text(*bytes))]
    OutOfMemory {
        /// The buffer, named after the argument that sized it.
        name: &'static str,
        /// Samples asked for.
        samples: usize,
        /// Bytes asked for.
        bytes: f64,
    },
}

/// Most samples any buffer sized by an argument may hold: 2^26 (2.3 h at 8 kHz, 512 MiB per
/// channel of 8-byte values; a full simulation trace of that length needs about 10 GB).
pub const MAX_SAMPLES: usize = 1 << 26;

/// `v` in plain notation when moderate, in exponent notation when huge or tiny.
/// `value` followed by its `unit`, or alone for a dimensionless one ("").
fn quantity(value: String, unit: &str) -> String {
    if unit.is_empty() {
        value
    } else {
        format!("{value} {unit}")
    }
}

fn number_text(v: f64) -> String {
    if v == 0.0 || (1e-4..1e6).contains(&v.abs()) || !v.is_finite() {
        format!("{v}")
    } else {
        format!("{v:e}")
    }
}

/// `bytes` \[B\] in words: "1.2 GB".
fn bytes_text(bytes: f64) -> String {
    let units = ["B", "kB", "MB", "GB", "TB", "PB", "EB"];
    let mut v = bytes;
    let mut k = 0;
    while v >= 1000.0 && k + 1 < units.len() {
        v /= 1000.0;
        k += 1;
    }
    format!("{v:.3} {}", units[k])
}

/// A sample count `samples` (already rounded, as a float, possibly non-finite) set by argument
/// `name = value [unit]` and sizing `channels` buffers of 8-byte values, checked against
/// [`MAX_SAMPLES`] before anything is allocated.
pub fn sample_count(
    name: &'static str,
    value: f64,
    unit: &'static str,
    samples: f64,
    channels: usize,
) -> Result<usize> {
    if samples.is_finite() && (0.0..=MAX_SAMPLES as f64).contains(&samples) {
        Ok(samples as usize)
    } else {
        Err(NiasaError::TooLarge {
            name,
            value,
            unit,
            samples,
            channels,
        })
    }
}

/// An empty vector with room for `n` values, allocated fallibly: [`NiasaError::OutOfMemory`]
/// (named `name`) when the allocator refuses, never an abort.
pub fn buffer<T>(name: &'static str, n: usize) -> Result<Vec<T>> {
    let mut v = Vec::new();
    v.try_reserve_exact(n)
        .map_err(|_| NiasaError::OutOfMemory {
            name,
            samples: n,
            bytes: n as f64 * std::mem::size_of::<T>() as f64,
        })?;
    Ok(v)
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

impl From<niasa_control::InvalidParameter> for NiasaError {
    /// A check of niasa-control (the one implementation of the number checks, shared with the
    /// drive's crate) as the core's error.
    fn from(e: niasa_control::InvalidParameter) -> Self {
        invalid(e.name, e.value, e.unit, e.reason)
    }
}

/// Checks that `value` is finite (niasa-control's check).
pub fn finite(name: &'static str, value: f64, unit: &'static str) -> Result<f64> {
    Ok(niasa_control::error::finite(name, value, unit)?)
}

/// Checks that `value` is finite and strictly positive (niasa-control's check).
pub fn positive(name: &'static str, value: f64, unit: &'static str) -> Result<f64> {
    Ok(niasa_control::error::positive(name, value, unit)?)
}

/// Checks that a frequency `hz` \[Hz\] lies below the Nyquist frequency of a loop sampled every
/// `period` seconds (a sampled law cannot act at or above it: it would alias).
pub fn below_nyquist(name: &'static str, hz: f64, period: f64) -> Result<f64> {
    let nyquist = 0.5 / period;
    if hz < nyquist {
        Ok(hz)
    } else {
        Err(NiasaError::Inconsistent {
            name,
            reason: format!(
                "{hz} Hz is at or above the Nyquist frequency of the stage's loop, {nyquist} Hz \
                 (half its sample rate): a sampled law cannot act there"
            ),
        })
    }
}

/// Checks that `value` is finite and not negative (niasa-control's check).
pub fn non_negative(name: &'static str, value: f64, unit: &'static str) -> Result<f64> {
    Ok(niasa_control::error::non_negative(name, value, unit)?)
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

    #[test]
    fn sample_counts_beyond_the_limit_name_argument_samples_and_memory() {
        assert_eq!(sample_count("duration", 1.0, "s", 8000.0, 14), Ok(8000));
        for n in [
            MAX_SAMPLES as f64 + 1.0,
            8e12,
            f64::INFINITY,
            f64::NAN,
            -1.0,
        ] {
            let e = sample_count("duration", 1e9, "s", n, 14).unwrap_err();
            assert!(matches!(e, NiasaError::TooLarge { .. }), "{n}");
        }
        let text = sample_count("duration", 1e9, "s", 8e12, 14)
            .unwrap_err()
            .to_string();
        assert!(text.contains("duration = 1e9 s") && text.contains("8.0000e12"));
        assert!(text.contains("896.000 TB"), "{text}");
    }

    #[test]
    fn a_refused_allocation_is_an_error() {
        let e = buffer::<f64>("record", usize::MAX / 4).unwrap_err();
        assert!(matches!(e, NiasaError::OutOfMemory { name: "record", .. }));
        assert!(buffer::<f64>("record", 10).unwrap().capacity() >= 10);
    }
}
