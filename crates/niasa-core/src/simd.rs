//! Runtime choice of the vector instruction set for the lock-step lanes, once per batch.
//!
//! The lane kernels ([`crate::plant::Plant::advance_lanes`], the Dahl kernel, the exponential's
//! lane form [`crate::exp::exp_lanes`]) are written once, generic, over `[f64; W]` arrays that
//! the compiler vectorises. [`run`] compiles a [`Kernel`] three times — for the baseline of the
//! build target (SSE2 on x86-64, NEON on aarch64: the portable path that builds everywhere), with
//! AVX2 and with AVX-512F (x86-64 only) — and runs the one chosen. FMA is enabled in none of them
//! (Rust never contracts `a·b + c` anyway): every path performs the same IEEE operations on each
//! element in the same order, so every path gives the same bits, which the tests check with each
//! path forced.
//!
//! What is vector code today: the plant substeps of shape-1 Dahl lanes (the campaigns' default
//! stage). The other friction models, a non-unit Dahl shape, a stage with a structural mode,
//! and every controller, noise draw and recorder run lane by lane inside the path's compiled
//! loop (scalar code, the same bits).
//!
//! The choice: [`Simd::best`] (the widest set the CPU has), unless the environment variable
//! `NIASA_SIMD` (`portable`, `avx2` or `avx512`; read once per process) or [`set_simd`] forces one.

use std::sync::atomic::{AtomicU8, Ordering};
use std::sync::OnceLock;

use crate::error::{NiasaError, Result};

/// An instruction-set path of the lane kernels.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum Simd {
    /// The build target's baseline (SSE2 on x86-64, NEON on aarch64): builds and runs
    /// everywhere.
    Portable,
    /// x86-64 with AVX2 (four doubles per register).
    Avx2,
    /// x86-64 with AVX-512F (eight doubles per register).
    Avx512,
}

impl Simd {
    /// Every path, narrowest first.
    pub const ALL: [Simd; 3] = [Simd::Portable, Simd::Avx2, Simd::Avx512];

    /// The path's name, as `NIASA_SIMD` and [`Simd::parse`] spell it.
    pub fn name(self) -> &'static str {
        match self {
            Simd::Portable => "portable",
            Simd::Avx2 => "avx2",
            Simd::Avx512 => "avx512",
        }
    }

    /// The path named `text` (`portable`, `avx2`, `avx512`); the error names `name`, the
    /// setting it came from.
    pub fn parse(name: &'static str, text: &str) -> Result<Simd> {
        Simd::ALL
            .into_iter()
            .find(|p| p.name() == text)
            .ok_or_else(|| NiasaError::Inconsistent {
                name,
                reason: format!("{text:?} is not a SIMD path (portable, avx2 or avx512)"),
            })
    }

    /// Whether this CPU (and build target) runs the path.
    pub fn available(self) -> bool {
        match self {
            Simd::Portable => true,
            #[cfg(target_arch = "x86_64")]
            Simd::Avx2 => std::arch::is_x86_feature_detected!("avx2"),
            #[cfg(target_arch = "x86_64")]
            Simd::Avx512 => std::arch::is_x86_feature_detected!("avx512f"),
            #[cfg(not(target_arch = "x86_64"))]
            Simd::Avx2 | Simd::Avx512 => false,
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

    fn code(self) -> u8 {
        match self {
            Simd::Portable => 1,
            Simd::Avx2 => 2,
            Simd::Avx512 => 3,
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
            reason: "is not valid text (portable, avx2 or avx512)".into(),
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

/// Work whose code is compiled once per path: [`Kernel::run`] must be `#[inline(always)]`
/// (and everything it calls in its hot loop), so that it is compiled into each path's wrapper
/// with that path's instruction set.
pub trait Kernel {
    /// What the work returns.
    type Output;

    /// Does the work.
    fn run(self) -> Self::Output;
}

/// Runs `kernel` compiled for `path` (the portable one when this CPU cannot run `path`).
pub fn run<K: Kernel>(path: Simd, kernel: K) -> K::Output {
    #[cfg(target_arch = "x86_64")]
    {
        if path == Simd::Avx512 && Simd::Avx512.available() {
            // SAFETY: the CPU has AVX-512F (checked just above).
            return unsafe { run_avx512(kernel) };
        }
        if path == Simd::Avx2 && Simd::Avx2.available() {
            // SAFETY: the CPU has AVX2 (checked just above).
            return unsafe { run_avx2(kernel) };
        }
    }
    let _ = path;
    kernel.run()
}

/// [`Kernel::run`] compiled with AVX2.
///
/// # Safety
/// The CPU must have AVX2.
#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2")]
unsafe fn run_avx2<K: Kernel>(kernel: K) -> K::Output {
    kernel.run()
}

/// [`Kernel::run`] compiled with AVX-512F.
///
/// # Safety
/// The CPU must have AVX-512F.
#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx512f")]
unsafe fn run_avx512<K: Kernel>(kernel: K) -> K::Output {
    kernel.run()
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
