//! Runtime choice of the instruction set for the lock-step lanes, once per batch.
//!
//! Paths: `portable` (the lanes' scalar code, built for the target's baseline: runs everywhere,
//! aarch64 included) and `avx2` (x86-64 with AVX2: the shape-1 Dahl plant substeps of four lanes
//! in one 256-bit register, with the exponential's four-lane form
//! [`crate::exp::exp_avx2`]). FMA is used by neither (Rust never contracts `a·b + c`): both
//! perform the same IEEE operations on each lane in the same order, so both give the same bits,
//! which the tests check with each path forced. There is no AVX-512 path: this project's
//! machines have no AVX-512 CPU to prove one on; an AVX-512 CPU runs the AVX2 path.
//!
//! What is vector code: on AVX2, a lock-step segment of two to eight loops whose plants are
//! shape-1 Dahl without a structural mode and whose laws are a plain PID or PID + NIASA
//! (shape-1 model) in f64, recording the error only (a campaign's chains on its default stage),
//! runs whole samples in 256-bit registers, each quantity of four lanes in one
//! (`crate::sim`'s lanes engine: noise, quantiser, controller, delay line, amplifier, plant,
//! divergence test). Otherwise the plant substeps of four shape-1 Dahl, LuGre or Maxwell-slip
//! lanes without a mode run in one register, of eight in two ([`Simd::plant_group`]), and the
//! noise draws of every group of four lanes (the streams' xoshiro256++ step and the ziggurat's
//! common case, `crate::noise`); the other friction models (elastoplastic, GMS), a Dahl shape
//! other than 1, a stage with a structural mode, a group of fewer than four lanes, every other
//! controller and recorder run lane by lane (the portable code) on either path.
//!
//! The choice: [`Simd::best`] (the widest path the CPU has), unless the environment variable
//! `NIASA_SIMD` (`portable` or `avx2`; read once per process) or [`set_simd`] forces one.

use std::sync::atomic::{AtomicU8, Ordering};
use std::sync::OnceLock;

use crate::error::{NiasaError, Result};

/// An instruction-set path of the lane kernels.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum Simd {
    /// The lanes' scalar code, built for the target's baseline: runs everywhere.
    Portable,
    /// x86-64 with AVX2: four doubles per register.
    Avx2,
}

impl Simd {
    /// Every path, narrowest first.
    pub const ALL: [Simd; 2] = [Simd::Portable, Simd::Avx2];

    /// The path's name, as `NIASA_SIMD` and [`Simd::parse`] spell it.
    pub fn name(self) -> &'static str {
        match self {
            Simd::Portable => "portable",
            Simd::Avx2 => "avx2",
        }
    }

    /// The path named `text` (`portable` or `avx2`); the error names `name`, the setting it
    /// came from.
    pub fn parse(name: &'static str, text: &str) -> Result<Simd> {
        Simd::ALL
            .into_iter()
            .find(|p| p.name() == text)
            .ok_or_else(|| NiasaError::Inconsistent {
                name,
                reason: format!("{text:?} is not a SIMD path (portable or avx2)"),
            })
    }

    /// Whether this CPU (and build target) runs the path.
    pub fn available(self) -> bool {
        match self {
            Simd::Portable => true,
            #[cfg(target_arch = "x86_64")]
            Simd::Avx2 => std::arch::is_x86_feature_detected!("avx2"),
            #[cfg(not(target_arch = "x86_64"))]
            Simd::Avx2 => false,
        }
    }

    /// The widest path this CPU runs.
    pub fn best() -> Simd {
        Simd::ALL
            .into_iter()
            .rev()
            .find(|p| p.available())
            .unwrap_or(Simd::Portable)
    }

    /// The path, or an error naming `name` when this CPU cannot run it.
    fn checked(self, name: &'static str) -> Result<Simd> {
        if self.available() {
            Ok(self)
        } else {
            Err(NiasaError::Inconsistent {
                name,
                reason: format!(
                    "this CPU (or build target) cannot run the {} path",
                    self.name()
                ),
            })
        }
    }

    /// How many lanes the plant kernel advances in one call at most: on AVX2 eight (two
    /// vector registers a quantity, two independent chains side by side: measured faster than
    /// two calls of four, `cargo bench --bench loop -- plant_lanes`); on the portable path four
    /// (eight interleaved scalar lanes spill registers: measured slower than two calls of four).
    pub fn plant_group(self) -> usize {
        match self {
            Simd::Portable => 4,
            Simd::Avx2 => 8,
        }
    }

    /// The path's code in [`FORCED`] (0 is "none forced").
    fn code(self) -> u8 {
        match self {
            Simd::Portable => 1,
            Simd::Avx2 => 2,
        }
    }
}

/// The path [`set_simd`] forced: 0 for none, else [`Simd::code`].
static FORCED: AtomicU8 = AtomicU8::new(0);

/// The path `NIASA_SIMD` names, checked, read once per process (`None` when unset).
fn from_environment() -> Result<Option<Simd>> {
    static ENV: OnceLock<Result<Option<Simd>>> = OnceLock::new();
    ENV.get_or_init(|| match std::env::var("NIASA_SIMD") {
        Ok(text) => Simd::parse("NIASA_SIMD", text.trim())?
            .checked("NIASA_SIMD")
            .map(Some),
        Err(std::env::VarError::NotPresent) => Ok(None),
        Err(std::env::VarError::NotUnicode(_)) => Err(NiasaError::Inconsistent {
            name: "NIASA_SIMD",
            reason: "is not valid text (portable or avx2)".into(),
        }),
    })
    .clone()
}

/// Forces every later batch onto `path` (`None`: back to `NIASA_SIMD`, or the best path). An
/// error, naming `simd`, when this CPU cannot run the path. Process-wide; results do not
/// depend on it (every path gives the same bits), only the speed does.
pub fn set_simd(path: Option<Simd>) -> Result<()> {
    let code = match path {
        Some(p) => p.checked("simd")?.code(),
        None => 0,
    };
    FORCED.store(code, Ordering::Relaxed);
    Ok(())
}

/// The path the next batch runs: [`set_simd`]'s, else `NIASA_SIMD`'s, else [`Simd::best`]. An
/// error when `NIASA_SIMD` names no path or one this CPU cannot run.
pub fn selected() -> Result<Simd> {
    let forced = FORCED.load(Ordering::Relaxed);
    if let Some(p) = Simd::ALL.into_iter().find(|p| p.code() == forced) {
        return Ok(p);
    }
    Ok(from_environment()?.unwrap_or_else(Simd::best))
}

/// `f64::clamp` / `Real::clamp` of four lanes: `lo` below `lo`, then `hi` above `hi` (NaN
/// stays NaN).
///
/// # Safety
/// The CPU must have AVX2 (inlined into its caller's AVX2 code).
#[cfg(target_arch = "x86_64")]
#[inline(always)]
pub(crate) unsafe fn clamp(
    x: core::arch::x86_64::__m256d,
    lo: core::arch::x86_64::__m256d,
    hi: core::arch::x86_64::__m256d,
) -> core::arch::x86_64::__m256d {
    use core::arch::x86_64::*;
    let x = _mm256_blendv_pd(x, lo, _mm256_cmp_pd::<_CMP_LT_OQ>(x, lo));
    _mm256_blendv_pd(x, hi, _mm256_cmp_pd::<_CMP_GT_OQ>(x, hi))
}

/// `G` registers of four lanes' values, lane `4g + k` in element `k` of the `g`-th, lane `l`'s
/// value `f(l)`.
#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2")]
#[inline]
pub(crate) fn lanes_of<const G: usize>(
    f: impl Fn(usize) -> f64,
) -> [core::arch::x86_64::__m256d; G] {
    use core::arch::x86_64::_mm256_setr_pd;
    core::array::from_fn(|g| _mm256_setr_pd(f(4 * g), f(4 * g + 1), f(4 * g + 2), f(4 * g + 3)))
}

/// The elements of `G` registers of four lanes (lane `4g + k`: element `k` of the `g`-th),
/// handed to `f(lane, value)` lane by lane.
#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2")]
#[inline]
pub(crate) fn each_lane<const G: usize>(
    r: &[core::arch::x86_64::__m256d; G],
    mut f: impl FnMut(usize, f64),
) {
    use core::arch::x86_64::_mm256_storeu_pd;
    for (g, r) in r.iter().enumerate() {
        let mut e = [0.0; 4];
        // SAFETY: `e` holds four doubles; the store needs no alignment.
        unsafe { _mm256_storeu_pd(e.as_mut_ptr(), *r) };
        for (k, e) in e.into_iter().enumerate() {
            f(4 * g + k, e);
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Fails if a path's name does not parse back to it, or a bad name is not an error naming
    /// its setting.
    #[test]
    fn names_round_trip_and_bad_names_are_errors() {
        for p in Simd::ALL {
            assert_eq!(Simd::parse("simd", p.name()).unwrap(), p);
        }
        let e = Simd::parse("NIASA_SIMD", "sse9").unwrap_err().to_string();
        assert!(e.contains("NIASA_SIMD") && e.contains("sse9"), "{e}");
        assert!(Simd::Portable.available() && Simd::best().available());
    }
}
