//! One simulation, and the metrics of one error record.

use niasa_core::control::Precision;
use niasa_core::{MetricSettings, NiasaError, Reference, StepMetrics};
use numpy::{IntoPyArray, PyReadonlyArray1, PyReadonlyArray2};
use pyo3::prelude::*;
use pyo3::types::PyDict;

use crate::convert::{copied, rows, PyController, PyStage, PyStart};
use crate::errors::{guarded, to_pyerr};

/// Runs one simulation; returns a dict of numpy arrays (SI units) and `move_end` \[s\].
#[pyfunction]
#[pyo3(signature = (stage, controller, position, velocity, acceleration, move_end, seed, start, injection=None, lookahead=None, jerk=None, controller_precision="f64"))]
#[allow(clippy::too_many_arguments)]
pub fn simulate<'py>(
    py: Python<'py>,
    stage: PyStage,
    controller: PyController,
    position: PyReadonlyArray1<'py, f64>,
    velocity: PyReadonlyArray1<'py, f64>,
    acceleration: PyReadonlyArray1<'py, f64>,
    move_end: f64,
    seed: u64,
    start: PyStart,
    injection: Option<PyReadonlyArray1<'py, f64>>,
    lookahead: Option<PyReadonlyArray2<'py, f64>>,
    jerk: Option<PyReadonlyArray1<'py, f64>>,
    controller_precision: &str,
) -> PyResult<Bound<'py, PyDict>> {
    let precision = Precision::parse(controller_precision).map_err(to_pyerr)?;
    let stage = stage.0;
    let controller = controller.0;
    let reference = Reference {
        position: copied("reference", position.as_slice()?)?,
        velocity: copied("reference", velocity.as_slice()?)?,
        acceleration: copied("reference", acceleration.as_slice()?)?,
        jerk: match &jerk {
            Some(a) => copied("reference", a.as_slice()?)?,
            None => Vec::new(),
        },
        move_end,
        injection: match &injection {
            Some(a) => copied("injection", a.as_slice()?)?,
            None => Vec::new(),
        },
        lookahead: match &lookahead {
            Some(a) => rows::<3>(a, "lookahead", "position [m], velocity [m/s], jerk [m/s^3]")?,
            None => Vec::new(),
        },
    };
    let start = niasa_core::Start {
        controller_precision: precision,
        ..start.0
    };
    let trace = py.detach(|| {
        guarded(|| niasa_core::simulate(&stage, &controller, &reference, seed, &start))
    })?;
    let d = PyDict::new(py);
    d.set_item("t", trace.t.into_pyarray(py))?;
    d.set_item("reference", trace.reference.into_pyarray(py))?;
    d.set_item("position", trace.position.into_pyarray(py))?;
    d.set_item("velocity", trace.velocity.into_pyarray(py))?;
    d.set_item("measured", trace.measured.into_pyarray(py))?;
    d.set_item("error", trace.error.into_pyarray(py))?;
    d.set_item("current", trace.current.into_pyarray(py))?;
    d.set_item("control", trace.control.into_pyarray(py))?;
    d.set_item("friction", trace.friction.into_pyarray(py))?;
    d.set_item("friction_model", trace.friction_model.into_pyarray(py))?;
    d.set_item("integrator", trace.integrator.into_pyarray(py))?;
    d.set_item("move_end", trace.move_end)?;
    Ok(d)
}

/// Metrics of one error record (see `niasa_core::metrics`): a dict of `settling` and `entry`
/// per tolerance \[s\], `in_position_noise` \[m\], `overshoot` \[m\], `peak_error` \[m\]; NaN where
/// undefined.
#[pyfunction]
#[allow(clippy::too_many_arguments)]
pub fn trace_metrics<'py>(
    py: Python<'py>,
    t: PyReadonlyArray1<'py, f64>,
    error: PyReadonlyArray1<'py, f64>,
    move_end: f64,
    direction: f64,
    tolerances: PyReadonlyArray1<'py, f64>,
    in_position_tol: f64,
    in_position_window: f64,
) -> PyResult<Bound<'py, PyDict>> {
    let (t, e, tols) = (t.as_slice()?, error.as_slice()?, tolerances.as_slice()?);
    let m = guarded(|| {
        if t.len() != e.len() {
            return Err(NiasaError::Inconsistent {
                name: "error",
                reason: format!("t has {} samples but error has {}", t.len(), e.len()),
            });
        }
        for &tol in tols {
            niasa_core::error::positive("tol", tol, "m")?;
        }
        niasa_core::error::positive("tol", in_position_tol, "m")?;
        niasa_core::error::positive("window", in_position_window, "s")?;
        let period = if t.len() > 1 {
            (t[t.len() - 1] - t[0]) / (t.len() - 1) as f64
        } else {
            1.0
        };
        let settings = MetricSettings {
            in_position_tol,
            in_position_window,
        };
        Ok(StepMetrics::of(
            |k| t[k],
            e,
            period,
            move_end,
            direction,
            tols,
            &settings,
        ))
    })?;
    metrics_dict(
        py,
        m.settling,
        m.entry,
        m.in_position_noise,
        m.overshoot,
        m.peak_error,
    )
}

/// A dict of metric arrays (per-step scalars become arrays, per-tolerance rows a 2-D array).
pub fn metrics_dict<'py, T: IntoPyObject<'py>>(
    py: Python<'py>,
    settling: T,
    entry: T,
    in_position_noise: impl IntoPyObject<'py>,
    overshoot: impl IntoPyObject<'py>,
    peak_error: impl IntoPyObject<'py>,
) -> PyResult<Bound<'py, PyDict>> {
    let d = PyDict::new(py);
    d.set_item("settling", settling)?;
    d.set_item("entry", entry)?;
    d.set_item("in_position_noise", in_position_noise)?;
    d.set_item("overshoot", overshoot)?;
    d.set_item("peak_error", peak_error)?;
    Ok(d)
}
