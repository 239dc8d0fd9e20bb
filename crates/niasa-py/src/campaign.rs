//! Campaigns: batches of chains of steps run in lock-step with the interpreter released.

use niasa_core::control::Precision;
use niasa_core::{
    Chain, ChainSettings, ChainStep, Controller, MetricSettings, NiasaError, StepMetrics, StepMove,
};
use numpy::{IntoPyArray, PyArrayMethods, PyReadonlyArray1};
use pyo3::prelude::*;
use pyo3::types::PyDict;

use crate::convert::{PyController, PyFriction, PyStage};
use crate::errors::{guarded, to_pyerr};
use crate::simulate::metrics_dict;

/// One chain of a batch, as the Python layer hands it over.
#[derive(FromPyObject)]
pub struct PyLane {
    controller: PyController,
    start: f64,
    targets: Vec<f64>,
    /// Per step: the drawn friction model (`None` keeps the stage's).
    friction: Vec<Option<PyFriction>>,
    recorded: Vec<bool>,
    seed: u64,
}

/// Runs a batch of chains of steps (see `niasa_core::chain`) in lock-step in one thread with
/// the interpreter released; returns, per chain, its recorded steps' metrics as a dict of
/// arrays (`settling`, `entry`: steps × tolerances \[s\]; `in_position_noise`, `overshoot`,
/// `peak_error`: per step \[m\]).
#[pyfunction]
#[pyo3(signature = (stage, lanes, accel, vmax, jerk, record, tolerances, in_position_tol, in_position_window, snap=None, controller_precision="f64"))]
#[allow(clippy::too_many_arguments)]
pub fn run_chains<'py>(
    py: Python<'py>,
    stage: PyStage,
    lanes: Vec<PyLane>,
    accel: f64,
    vmax: Option<f64>,
    jerk: Option<f64>,
    record: f64,
    tolerances: PyReadonlyArray1<'py, f64>,
    in_position_tol: f64,
    in_position_window: f64,
    snap: Option<f64>,
    controller_precision: &str,
) -> PyResult<Vec<Bound<'py, PyDict>>> {
    let stage = stage.0;
    let controller_precision = Precision::parse(controller_precision).map_err(to_pyerr)?;
    let settings = ChainSettings {
        step_move: StepMove {
            accel,
            vmax,
            jerk,
            snap,
            record,
        },
        tolerances: tolerances.as_slice()?.to_vec(),
        metrics: MetricSettings {
            in_position_tol,
            in_position_window,
        },
        controller_precision,
    };
    let mut chains = Vec::with_capacity(lanes.len());
    for lane in &lanes {
        let n = lane.targets.len();
        if lane.friction.len() != n || lane.recorded.len() != n {
            return Err(to_pyerr(NiasaError::Inconsistent {
                name: "steps",
                reason: "targets, friction and recorded must have one value per step".into(),
            }));
        }
        chains.push(Chain {
            start: lane.start,
            steps: (0..n)
                .map(|j| ChainStep {
                    target: lane.targets[j],
                    friction: lane.friction[j].as_ref().map(|f| f.0),
                    recorded: lane.recorded[j],
                })
                .collect(),
        });
    }
    let batch: Vec<(Controller, &Chain, u64)> = lanes
        .iter()
        .zip(&chains)
        .map(|(lane, chain)| (lane.controller.0, chain, lane.seed))
        .collect();
    let results = py.detach(|| guarded(|| niasa_core::run_chains(&stage, &settings, &batch)))?;
    let ntol = settings.tolerances.len();
    results
        .into_iter()
        .map(|steps| {
            let flat = |f: fn(&StepMetrics) -> &Vec<f64>| -> Vec<f64> {
                steps.iter().flat_map(|m| f(m).iter().copied()).collect()
            };
            let shape = [steps.len(), ntol];
            let settling = numpy::PyArray1::from_vec(py, flat(|m| &m.settling)).reshape(shape)?;
            let entry = numpy::PyArray1::from_vec(py, flat(|m| &m.entry)).reshape(shape)?;
            let col = |f: fn(&StepMetrics) -> f64| steps.iter().map(f).collect::<Vec<f64>>();
            metrics_dict(
                py,
                settling,
                entry,
                col(|m| m.in_position_noise).into_pyarray(py),
                col(|m| m.overshoot).into_pyarray(py),
                col(|m| m.peak_error).into_pyarray(py),
            )
        })
        .collect()
}
