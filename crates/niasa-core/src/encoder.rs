//! The encoder: white sensor noise, then quantisation to whole counts.

use crate::error::{non_negative, Result};

/// Encoder parameters.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Encoder {
    /// Resolution \[m\]: scale period / interpolation (4 µm / 65536 ≈ 61 pm on the ALS-130H).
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
    pub(crate) resolution: f64,
    pub(crate) inv: f64,
}

impl Quantiser {
    /// The measured position \[m\] for a (noisy) position \[m\]: a whole multiple of the resolution
    /// (nearest count, ties to even).
    #[inline(always)]
    pub fn measure(&self, x: f64) -> f64 {
        if self.resolution > 0.0 {
            round_to_integer(x * self.inv) * self.resolution
        } else {
            x
        }
    }
}

/// 1.5·2^52: for |c| < [`SMALL_COUNTS`], `(c + ROUND_MAGIC) - ROUND_MAGIC` is `c` rounded to the
/// nearest integer, ties to even.
pub(crate) const ROUND_MAGIC: f64 = 6_755_399_441_055_744.0;

/// 2^51: the counts below which [`ROUND_MAGIC`] rounds.
pub(crate) const SMALL_COUNTS: f64 = 2_251_799_813_685_248.0;

/// Rounds to the nearest integer, ties to even. For |c| < 2^51, adding and subtracting 1.5·2^52
/// leaves no fractional bits: plain SSE2 arithmetic, unlike `f64::round`, which is a library call
/// on baseline x86-64. Larger counts (never met on a stage) take the library path.
#[inline(always)]
fn round_to_integer(c: f64) -> f64 {
    if c.abs() < SMALL_COUNTS {
        (c + ROUND_MAGIC) - ROUND_MAGIC
    } else {
        c.round_ties_even()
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
        for &c in &[0.4, 0.6, -0.6, 2.5, 3.5, -2.5, 1e9 + 0.3, 4e15 + 0.5] {
            let r = round_to_integer(c);
            assert!(
                (r - c).abs() <= 0.5 && r == r.round_ties_even(),
                "{c} -> {r}"
            );
        }
    }
}
