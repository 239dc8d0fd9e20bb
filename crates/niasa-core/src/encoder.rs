//! The encoder: white sensor noise, then quantisation to whole counts.

use crate::error::{non_negative, Result};

/// Encoder parameters.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Encoder {
    /// Resolution [m]: scale period / interpolation (4 µm / 65536 ≈ 61 pm on the ALS-130H).
    /// Zero disables quantisation.
    pub resolution: f64,
}

impl Encoder {
    /// Validates the parameters.
    pub fn validate(&self) -> Result<()> {
        non_negative("encoder_resolution", self.resolution, "m")?;
        Ok(())
    }

    /// A quantiser with its reciprocal precomputed.
    pub fn quantiser(&self) -> Quantiser {
        Quantiser {
            resolution: self.resolution,
            inv: if self.resolution > 0.0 {
                1.0 / self.resolution
            } else {
                0.0
            },
        }
    }
}

/// Rounds positions to the nearest whole count.
#[derive(Debug, Clone, Copy)]
pub struct Quantiser {
    resolution: f64,
    inv: f64,
}

impl Quantiser {
    /// The measured position [m] for a (noisy) position [m]: a whole multiple of the resolution.
    #[inline(always)]
    pub fn measure(&self, x: f64) -> f64 {
        if self.resolution > 0.0 {
            (x * self.inv).round() * self.resolution
        } else {
            x
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn quantises_to_whole_counts() {
        let q = Encoder {
            resolution: 4e-6 / 65536.0,
        }
        .quantiser();
        for &x in &[0.0, 1.234e-9, -7.77e-6, 5e-3] {
            let m = q.measure(x);
            let counts = m / (4e-6 / 65536.0);
            assert!((counts - counts.round()).abs() < 1e-6);
            assert!((m - x).abs() <= 0.5 * 4e-6 / 65536.0 * (1.0 + 1e-9));
        }
        assert_eq!(Encoder { resolution: 0.0 }.quantiser().measure(1.23), 1.23);
    }
}
