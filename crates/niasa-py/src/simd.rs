//! The lock-step lanes' instruction-set path (niasa-core's `simd`): force one, read the one in
//! use, list those this CPU runs.

use niasa_core::simd::{self, Simd};
use pyo3::prelude::*;

use crate::errors::guarded;

/// Forces every later campaign batch of this process onto the path named `path` (`"portable"`
/// or `"avx2"`), or `None` for the default (`NIASA_SIMD`, else the widest this CPU runs);
/// raises ParameterError naming `simd` for an unknown path or one this CPU cannot run.
#[pyfunction]
#[pyo3(signature = (path=None))]
pub fn set_simd(path: Option<&str>) -> PyResult<()> {
    guarded(|| match path {
        Some(text) => simd::set_simd(Some(Simd::parse("simd", text)?)),
        None => simd::set_simd(None),
    })
}

/// The name of the path the next batch runs; raises ParameterError naming `NIASA_SIMD` when
/// that variable names no path or one this CPU cannot run.
#[pyfunction]
pub fn selected_simd() -> PyResult<&'static str> {
    guarded(|| simd::selected().map(Simd::name))
}

/// The names of the paths this CPU runs, narrowest first.
#[pyfunction]
pub fn simd_paths() -> Vec<&'static str> {
    Simd::ALL
        .into_iter()
        .filter(|p| p.available())
        .map(Simd::name)
        .collect()
}
