//! The friction-free loop: plant, controller and loop responses, PID factors, closed-loop poles.

use niasa_core::linear::{self, ClosedLoop, C64};
use niasa_core::NiasaError;
use numpy::{Complex64, IntoPyArray, PyArray1, PyReadonlyArray1};
use pyo3::prelude::*;

use crate::convert::{PyController, PyStage};
use crate::errors::guarded;

/// A 1-D complex128 numpy array.
type ComplexArray<'py> = Bound<'py, PyArray1<Complex64>>;

fn complex(py: Python<'_>, values: Vec<C64>) -> ComplexArray<'_> {
    values.into_pyarray(py)
}

/// `response` at the frequencies `freqs` \[Hz\], its error mapped, as a complex array.
fn at<'py>(
    py: Python<'py>,
    freqs: PyReadonlyArray1<'py, f64>,
    response: impl FnOnce(&[f64]) -> Result<Vec<C64>, NiasaError>,
) -> PyResult<ComplexArray<'py>> {
    let freqs = freqs.as_slice()?;
    Ok(complex(py, guarded(|| response(freqs))?))
}

/// The discrete plant `P` from force command \[N\] to measured position \[m\] at `freqs` \[Hz\].
#[pyfunction]
pub fn plant_response<'py>(
    py: Python<'py>,
    stage: PyStage,
    freqs: PyReadonlyArray1<'py, f64>,
) -> PyResult<ComplexArray<'py>> {
    at(py, freqs, |freqs| linear::plant_response(&stage.0, freqs))
}

/// The plant's exact zero-order-hold matrices: `(A_d, b_command, b_force, delay, period)`, the
/// state `[x [m], v [m/s](, i [A])]`, the command \[N\] and a force on the mass \[N\] as inputs;
/// `delay` \[samples\] and `period` \[s\].
#[pyfunction]
pub fn plant_matrices<'py>(py: Python<'py>, stage: PyStage) -> PyResult<PlantMatrices<'py>> {
    let stage = stage.0;
    let plant = guarded(|| Ok(linear::DiscretePlant::new(&stage)))?;
    let n = plant.states();
    let rows: Vec<Vec<f64>> = (0..n)
        .map(|r| plant.a.row(r).iter().copied().collect())
        .collect();
    Ok((
        numpy::PyArray2::from_vec2(py, &rows)?,
        plant.b_command.as_slice().to_vec().into_pyarray(py),
        plant.b_force.as_slice().to_vec().into_pyarray(py),
        plant.delay,
        plant.period,
    ))
}

/// `(A_d, b_command, b_force, delay, period)` of [`plant_matrices`].
type PlantMatrices<'py> = (
    Bound<'py, numpy::PyArray2<f64>>,
    Bound<'py, PyArray1<f64>>,
    Bound<'py, PyArray1<f64>>,
    usize,
    f64,
);

/// The discrete base PID `C` \[N/m\] of `controller` at `freqs` \[Hz\].
#[pyfunction]
pub fn controller_response<'py>(
    py: Python<'py>,
    stage: PyStage,
    controller: PyController,
    freqs: PyReadonlyArray1<'py, f64>,
) -> PyResult<ComplexArray<'py>> {
    at(py, freqs, |freqs| {
        linear::controller_response(&stage.0, &controller.0, freqs)
    })
}

/// The loop transmission `L = C P` of the friction-free loop at `freqs` \[Hz\].
#[pyfunction]
pub fn loop_response<'py>(
    py: Python<'py>,
    stage: PyStage,
    controller: PyController,
    freqs: PyReadonlyArray1<'py, f64>,
) -> PyResult<ComplexArray<'py>> {
    at(py, freqs, |freqs| {
        linear::loop_response(&stage.0, &controller.0, freqs)
    })
}

/// The PID's integral \[s\] and filtered-derivative \[1/s\] factors at `freqs` \[Hz\] for a
/// derivative low-pass corner `derivative_cutoff` \[Hz\] (None: unfiltered).
#[pyfunction]
#[pyo3(signature = (stage, derivative_cutoff, freqs))]
pub fn pid_terms<'py>(
    py: Python<'py>,
    stage: PyStage,
    derivative_cutoff: Option<f64>,
    freqs: PyReadonlyArray1<'py, f64>,
) -> PyResult<(ComplexArray<'py>, ComplexArray<'py>)> {
    let (stage, freqs) = (stage.0, freqs.as_slice()?);
    let (i, d): (Vec<C64>, Vec<C64>) = guarded(|| {
        let t = stage.period();
        Ok(linear::unit_circle(&stage, freqs)?
            .into_iter()
            .map(|z| linear::pid_terms(derivative_cutoff, t, z))
            .unzip())
    })?;
    Ok((complex(py, i), complex(py, d)))
}

/// The poles (z-plane) of the friction-free closed loop of `stage` under `controller`'s base PID.
#[pyfunction]
pub fn closed_loop_poles<'py>(
    py: Python<'py>,
    stage: PyStage,
    controller: PyController,
) -> PyResult<ComplexArray<'py>> {
    let stage = stage.0;
    let poles = py.detach(|| guarded(|| Ok(ClosedLoop::new(&stage, &controller.0).poles())))?;
    Ok(complex(py, poles))
}
