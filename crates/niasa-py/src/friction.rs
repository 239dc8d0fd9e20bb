//! The friction family: validation, force along a motion, Dahl fit costs and slopes,
//! Maxwell-slip matching.

use niasa_core::friction::{fit_costs, DahlState};
use niasa_core::{Dahl, MaxwellSlip, NiasaError};
use numpy::{IntoPyArray, PyArray1, PyReadonlyArray1, PyReadonlyArray2};
use pyo3::prelude::*;

use crate::convert::{rows, Array, PyFriction};
use crate::errors::guarded;

/// Validates a friction model of any kind; raises ParameterError.
#[pyfunction]
pub fn validate_friction(model: PyFriction) -> PyResult<()> {
    guarded(|| model.0.validate())
}

/// Friction force \[N\] of `model` along positions `path` \[m\] at times `t` \[s\] (empty for a
/// rate-independent model), from a state at rest holding `f0` \[N\] at `path[0]`.
#[pyfunction]
pub fn friction_force<'py>(
    py: Python<'py>,
    model: PyFriction,
    path: PyReadonlyArray1<'py, f64>,
    t: PyReadonlyArray1<'py, f64>,
    f0: f64,
) -> PyResult<Array<'py>> {
    let (path, t) = (path.as_slice()?, t.as_slice()?);
    let out = py.detach(|| guarded(|| model.0.force_along_path(path, t, f0)))?;
    Ok(out.into_pyarray(py))
}

/// Local slopes `dF/dx` \[N/m\] of a Dahl model at forces `force` \[N\] for motion in
/// `direction` (the sign of each entry; one entry applies to every force).
#[pyfunction]
pub fn dahl_slope<'py>(
    py: Python<'py>,
    sigma: f64,
    fc: f64,
    shape: f64,
    force: PyReadonlyArray1<'py, f64>,
    direction: PyReadonlyArray1<'py, f64>,
) -> PyResult<Array<'py>> {
    let (force, direction) = (force.as_slice()?, direction.as_slice()?);
    let out = guarded(|| {
        let model = Dahl::new(sigma, fc, shape)?;
        if !(direction.len() == 1 || direction.len() == force.len()) {
            return Err(NiasaError::Inconsistent {
                name: "direction",
                reason: format!("{} directions for {} forces", direction.len(), force.len()),
            });
        }
        let mut out = niasa_core::error::buffer("force", force.len())?;
        for (k, &f) in force.iter().enumerate() {
            let s = direction[if direction.len() == 1 { 0 } else { k }];
            out.push(DahlState::at(model, f, s).slope());
        }
        Ok(out)
    })?;
    Ok(out.into_pyarray(py))
}

/// `(stiffness [N/m], slip_force [N])` of the Maxwell-slip model of `elements` elements whose
/// virgin curve matches the Dahl model `(sigma, fc)` (see `MaxwellSlip::matching`).
#[pyfunction]
pub fn maxwell_slip_matching(
    sigma: f64,
    fc: f64,
    shape: f64,
    elements: usize,
) -> PyResult<(Vec<f64>, Vec<f64>)> {
    let m = guarded(|| MaxwellSlip::matching(&Dahl::new(sigma, fc, shape)?, elements))?;
    Ok((m.stiffness().to_vec(), m.slip_force().to_vec()))
}

/// `(sse, bias)` arrays of `dahl_fit_costs`.
type CostsOut<'py> = PyResult<(Bound<'py, PyArray1<f64>>, Bound<'py, PyArray1<f64>>)>;

/// Fit costs of the Dahl model for many parameter rows `[sigma, fc, shape, r0]` (see
/// `niasa_core::friction::fit_costs`): returns `(sse [N²], bias [N])` arrays.
#[pyfunction]
pub fn dahl_fit_costs<'py>(
    py: Python<'py>,
    path: PyReadonlyArray1<'py, f64>,
    target: PyReadonlyArray1<'py, f64>,
    params: PyReadonlyArray2<'py, f64>,
) -> CostsOut<'py> {
    let (path, target) = (path.as_slice()?, target.as_slice()?);
    let rows = rows::<4>(&params, "params", "sigma, fc, shape, r0")?;
    let costs = py.detach(|| guarded(|| fit_costs(path, target, &rows)))?;
    let (sse, bias): (Vec<f64>, Vec<f64>) = costs.into_iter().unzip();
    Ok((sse.into_pyarray(py), bias.into_pyarray(py)))
}
