//! Python bindings of niasa-core: conversion, error mapping, releasing the interpreter.
//!
//! One file per concept: `errors` maps core errors (one `From`) and guards against panics,
//! `convert` turns the Python layer's objects into core structs (family members dispatched
//! on their declared `kind`), and `friction`, `profiles`, `simulate`, `campaign`, `linear`, `simd`, `variation` hold
//! the functions. Inputs are converted first, the core runs with the interpreter detached, and
//! outputs are moved into numpy arrays without copying.

mod campaign;
mod convert;
mod errors;
mod friction;
mod linear;
mod profiles;
mod simd;
mod simulate;
mod variation;

use niasa_core::Controller;
use pyo3::prelude::*;

use convert::{PyController, PyStage};
use errors::guarded;

/// The embedded default stage (ALS-130H) as the dict of its Python `Stage` (`to_dict()` form).
#[pyfunction]
fn als130h(py: Python<'_>) -> PyResult<Bound<'_, PyAny>> {
    Ok(pythonize::pythonize(py, &niasa_core::Stage::als130h())?)
}

/// Validates a stage; raises ParameterError.
#[pyfunction]
fn validate_stage(stage: PyStage) -> PyResult<()> {
    guarded(|| stage.0.validate())
}

/// Validates a controller of any kind; raises ParameterError.
#[pyfunction]
fn validate_controller(controller: PyController) -> PyResult<()> {
    let c: Controller = controller.0;
    guarded(|| c.validate())
}

/// The compiled core of niasa.
#[pymodule]
fn _core(m: &Bound<'_, PyModule>) -> PyResult<()> {
    errors::install_panic_hook();
    m.add_function(wrap_pyfunction!(errors::panic, m)?)?;
    m.add_function(wrap_pyfunction!(als130h, m)?)?;
    m.add_function(wrap_pyfunction!(validate_stage, m)?)?;
    m.add_function(wrap_pyfunction!(validate_controller, m)?)?;
    m.add_function(wrap_pyfunction!(friction::validate_friction, m)?)?;
    m.add_function(wrap_pyfunction!(friction::friction_force, m)?)?;
    m.add_function(wrap_pyfunction!(friction::dahl_slope, m)?)?;
    m.add_function(wrap_pyfunction!(friction::dahl_fit_costs, m)?)?;
    m.add_function(wrap_pyfunction!(friction::maxwell_slip_matching, m)?)?;
    m.add_function(wrap_pyfunction!(profiles::record_samples, m)?)?;
    m.add_function(wrap_pyfunction!(profiles::point_to_point_plan, m)?)?;
    m.add_function(wrap_pyfunction!(profiles::point_to_point_sample, m)?)?;
    m.add_function(wrap_pyfunction!(profiles::decaying_sine_sample, m)?)?;
    m.add_function(wrap_pyfunction!(profiles::reference_from_positions, m)?)?;
    m.add_function(wrap_pyfunction!(simulate::simulate, m)?)?;
    m.add_function(wrap_pyfunction!(simulate::trace_metrics, m)?)?;
    m.add_function(wrap_pyfunction!(campaign::run_chains, m)?)?;
    m.add_function(wrap_pyfunction!(simd::set_simd, m)?)?;
    m.add_function(wrap_pyfunction!(simd::selected_simd, m)?)?;
    m.add_function(wrap_pyfunction!(simd::simd_paths, m)?)?;
    m.add_function(wrap_pyfunction!(linear::plant_matrices, m)?)?;
    m.add_function(wrap_pyfunction!(linear::plant_response, m)?)?;
    m.add_function(wrap_pyfunction!(linear::controller_response, m)?)?;
    m.add_function(wrap_pyfunction!(linear::loop_response, m)?)?;
    m.add_function(wrap_pyfunction!(linear::pid_terms, m)?)?;
    m.add_function(wrap_pyfunction!(linear::closed_loop_poles, m)?)?;
    m.add_function(wrap_pyfunction!(variation::normal_cdf, m)?)?;
    m.add_function(wrap_pyfunction!(variation::normal_ppf, m)?)?;
    m.add_function(wrap_pyfunction!(variation::truncated_normal_fit, m)?)?;
    m.add_function(wrap_pyfunction!(variation::truncated_normal_moments, m)?)?;
    m.add_function(wrap_pyfunction!(variation::truncated_normal_sample, m)?)?;
    m.add("DEFAULT_SUBSTEPS", niasa_core::stage::DEFAULT_SUBSTEPS)?;
    m.add("MAX_ELEMENTS", niasa_core::friction::MAX_ELEMENTS)?;
    let mode = niasa_core::stage::ALS130H_FLEXIBLE_MODE;
    m.add(
        "ALS130H_FLEXIBLE_MODE",
        (mode.frequency_hz, mode.damping, mode.mass_ratio),
    )?;
    m.add("__version__", env!("CARGO_PKG_VERSION"))?;
    Ok(())
}
