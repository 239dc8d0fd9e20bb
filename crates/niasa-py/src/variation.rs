//! Per-step variation: the standard normal CDF and quantile, and the truncated normal's moment
//! fit, moments and inversion sampler (niasa-core's `truncated_normal`, the same bits on every
//! CPU).

use niasa_core::truncated_normal::{normal_cdf as cdf, normal_ppf as ppf};
use niasa_core::TruncatedNormal;
use numpy::{IntoPyArray, PyReadonlyArray1};
use pyo3::prelude::*;

use crate::convert::Array;
use crate::errors::guarded;

/// `f` applied to every value of `x`, with the interpreter detached.
fn map<'py>(
    py: Python<'py>,
    x: PyReadonlyArray1<'py, f64>,
    f: fn(f64) -> f64,
) -> PyResult<Array<'py>> {
    let x = x.as_slice()?;
    let out: Vec<f64> = py.detach(|| x.iter().map(|&v| f(v)).collect());
    Ok(out.into_pyarray(py))
}

/// The standard normal CDF `Φ(x)` of every value of `x` (its complement is `Φ(−x)`).
#[pyfunction]
pub fn normal_cdf<'py>(py: Python<'py>, x: PyReadonlyArray1<'py, f64>) -> PyResult<Array<'py>> {
    map(py, x, cdf)
}

/// The standard normal quantile `Φ⁻¹(p)` of every probability of `p` (NaN outside `[0, 1]`).
#[pyfunction]
pub fn normal_ppf<'py>(py: Python<'py>, p: PyReadonlyArray1<'py, f64>) -> PyResult<Array<'py>> {
    map(py, p, ppf)
}

/// `(loc, scale)` of the normal whose truncation to `[low, high]` has `mean` and `std` (one
/// unit for all); raises ParameterError naming the argument.
#[pyfunction]
pub fn truncated_normal_fit(mean: f64, std: f64, low: f64, high: f64) -> PyResult<(f64, f64)> {
    let tn = guarded(|| TruncatedNormal::fit(mean, std, low, high))?;
    Ok((tn.loc, tn.scale))
}

/// `(mean, std)` of the normal of `loc`, `scale` truncated to `[low, high]`.
#[pyfunction]
pub fn truncated_normal_moments(loc: f64, scale: f64, low: f64, high: f64) -> PyResult<(f64, f64)> {
    guarded(|| Ok(TruncatedNormal::new(loc, scale, low, high)?.moments()))
}

/// Draws of the normal of `loc`, `scale` truncated to `[low, high]` by inversion of the
/// uniforms `u` in `[0, 1)`, one per uniform.
#[pyfunction]
pub fn truncated_normal_sample<'py>(
    py: Python<'py>,
    loc: f64,
    scale: f64,
    low: f64,
    high: f64,
    u: PyReadonlyArray1<'py, f64>,
) -> PyResult<Array<'py>> {
    let u = u.as_slice()?;
    let tn = guarded(|| TruncatedNormal::new(loc, scale, low, high))?;
    let out = py.detach(|| tn.sample(u));
    Ok(out.into_pyarray(py))
}
