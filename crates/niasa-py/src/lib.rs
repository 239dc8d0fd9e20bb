//! Python bindings of niasa-core: conversion, error mapping, releasing the interpreter.
//!
//! Inputs are extracted from the Python layer's frozen dataclasses by attribute, converted into
//! core structs, the core runs with the interpreter detached, and outputs are moved into numpy
//! arrays without copying. Core errors map to the exception classes of `niasa.errors`; a panic
//! in the core is caught and raised as `niasa.errors.InternalError`, never as an abort.

use std::cell::RefCell;
use std::panic::{catch_unwind, AssertUnwindSafe};

use niasa_core::amplifier::Amplifier;
use niasa_core::encoder::Encoder;
use niasa_core::{
    friction, Chain, ChainStep, Controller, Dahl, DecayingSine, MetricSettings, NiasaError,
    PointToPoint, Reference, StepMetrics, StepMove,
};
use numpy::PyArrayMethods;
use numpy::{IntoPyArray, PyArray1, PyReadonlyArray1, PyReadonlyArray2};
use pyo3::prelude::*;
use pyo3::types::PyDict;

/// The Python exception for a core error.
fn to_pyerr(e: NiasaError) -> PyErr {
    Python::attach(|py| {
        let errors = match py.import("niasa.errors") {
            Ok(m) => m,
            Err(err) => return err,
        };
        let (class, args): (&str, Vec<Py<PyAny>>) = match &e {
            NiasaError::InvalidParameter { name, .. }
            | NiasaError::Inconsistent { name, .. }
            | NiasaError::TooLarge { name, .. } => (
                "ParameterError",
                vec![
                    e.to_string().into_pyobject(py).unwrap().into_any().unbind(),
                    name.into_pyobject(py).unwrap().into_any().unbind(),
                ],
            ),
            NiasaError::Diverged { time, sample, .. } => (
                "DivergenceError",
                vec![
                    e.to_string().into_pyobject(py).unwrap().into_any().unbind(),
                    time.into_pyobject(py).unwrap().into_any().unbind(),
                    sample.into_pyobject(py).unwrap().into_any().unbind(),
                ],
            ),
            NiasaError::OutOfMemory { .. } => {
                return pyo3::exceptions::PyMemoryError::new_err(e.to_string());
            }
        };
        match errors
            .getattr(class)
            .and_then(|c| c.call1(pyo3::types::PyTuple::new(py, args)?))
        {
            Ok(obj) => PyErr::from_value(obj),
            Err(err) => err,
        }
    })
}

thread_local! {
    /// The last panic of this thread inside [`guarded`]: message and location.
    static PANIC: RefCell<Option<String>> = const { RefCell::new(None) };
}

/// Installed once at import: a panic is recorded for [`guarded`] to raise as `InternalError`
/// (message and location), instead of being printed to stderr with a backtrace.
fn install_panic_hook() {
    std::panic::set_hook(Box::new(|info| {
        PANIC.with(|p| *p.borrow_mut() = Some(info.to_string()));
    }));
}

/// Runs core code, turning errors into Python exceptions and a panic into `InternalError`.
fn guarded<T>(f: impl FnOnce() -> Result<T, NiasaError>) -> PyResult<T> {
    match catch_unwind(AssertUnwindSafe(f)) {
        Ok(Ok(v)) => Ok(v),
        Ok(Err(e)) => Err(to_pyerr(e)),
        Err(payload) => {
            let msg = PANIC.with(|p| p.borrow_mut().take()).unwrap_or_else(|| {
                payload
                    .downcast_ref::<&str>()
                    .map(|s| s.to_string())
                    .or_else(|| payload.downcast_ref::<String>().cloned())
                    .unwrap_or_else(|| "unknown panic".into())
            });
            Python::attach(|py| {
                let class = py.import("niasa.errors")?.getattr("InternalError")?;
                Err(PyErr::from_value(
                    class.call1((format!("internal error in niasa-core: {msg}"),))?,
                ))
            })
        }
    }
}

#[derive(FromPyObject)]
struct PyDahl {
    sigma: f64,
    fc: f64,
    shape: f64,
}

impl From<&PyDahl> for Dahl {
    fn from(d: &PyDahl) -> Self {
        Dahl {
            sigma: d.sigma,
            fc: d.fc,
            shape: d.shape,
        }
    }
}

#[derive(FromPyObject)]
struct PyStage {
    mass: f64,
    friction: Option<PyDahl>,
    sample_rate: f64,
    encoder_resolution: f64,
    force_constant: f64,
    current_limit: f64,
    current_bandwidth: Option<f64>,
    substeps: usize,
    delay_samples: usize,
    sensor_noise: f64,
    force_noise: f64,
    bias_force: f64,
    viscous: f64,
    travel: f64,
}

impl From<&PyStage> for niasa_core::Stage {
    fn from(s: &PyStage) -> Self {
        niasa_core::Stage {
            mass: s.mass,
            friction: s.friction.as_ref().map(Dahl::from),
            sample_rate: s.sample_rate,
            encoder: Encoder {
                resolution: s.encoder_resolution,
            },
            amplifier: Amplifier {
                force_constant: s.force_constant,
                current_limit: s.current_limit,
                current_bandwidth: s.current_bandwidth,
            },
            substeps: s.substeps,
            delay_samples: s.delay_samples,
            sensor_noise: s.sensor_noise,
            force_noise: s.force_noise,
            bias_force: s.bias_force,
            viscous: s.viscous,
            travel: s.travel,
        }
    }
}

#[derive(FromPyObject)]
struct PyPid {
    kp: f64,
    ki: f64,
    kd: f64,
    derivative_cutoff: Option<f64>,
    kvff: f64,
    kaff: f64,
}

impl From<&PyPid> for niasa_core::Pid {
    fn from(p: &PyPid) -> Self {
        niasa_core::Pid {
            kp: p.kp,
            ki: p.ki,
            kd: p.kd,
            derivative_cutoff: p.derivative_cutoff,
            kvff: p.kvff,
            kaff: p.kaff,
        }
    }
}

#[derive(FromPyObject)]
struct PyNiasa {
    pid: PyPid,
    tau_d: f64,
    sigma_hat: f64,
    fc_hat: f64,
    shape: f64,
}

/// A controller: NIASA objects carry a `pid` attribute, plain PIDs do not.
#[derive(FromPyObject)]
enum PyController {
    Niasa(PyNiasa),
    Pid(PyPid),
}

impl From<&PyController> for Controller {
    fn from(c: &PyController) -> Self {
        match c {
            PyController::Pid(p) => Controller::pid(p.into()),
            PyController::Niasa(n) => Controller {
                pid: (&n.pid).into(),
                niasa: Some(niasa_core::NiasaModel {
                    tau_d: n.tau_d,
                    model: Dahl {
                        sigma: n.sigma_hat,
                        fc: n.fc_hat,
                        shape: n.shape,
                    },
                }),
            },
        }
    }
}

#[derive(FromPyObject)]
struct PyStart {
    position: Option<f64>,
    velocity: f64,
    friction: f64,
    friction_model: f64,
    integrator: f64,
}

/// The embedded default stage (ALS-130H) as a dict of the Python `Stage` fields.
#[pyfunction]
fn als130h(py: Python<'_>) -> PyResult<Bound<'_, PyDict>> {
    let s = niasa_core::Stage::als130h();
    let d = PyDict::new(py);
    d.set_item("mass", s.mass)?;
    let f = s.friction.expect("the default stage has friction");
    d.set_item("friction", (f.sigma, f.fc, f.shape))?;
    d.set_item("sample_rate", s.sample_rate)?;
    d.set_item("encoder_resolution", s.encoder.resolution)?;
    d.set_item("force_constant", s.amplifier.force_constant)?;
    d.set_item("current_limit", s.amplifier.current_limit)?;
    d.set_item("current_bandwidth", s.amplifier.current_bandwidth)?;
    d.set_item("substeps", s.substeps)?;
    d.set_item("delay_samples", s.delay_samples)?;
    d.set_item("sensor_noise", s.sensor_noise)?;
    d.set_item("force_noise", s.force_noise)?;
    d.set_item("bias_force", s.bias_force)?;
    d.set_item("viscous", s.viscous)?;
    d.set_item("travel", s.travel)?;
    Ok(d)
}

/// Panics inside the core's guard with `message`: for the test that a panic becomes
/// `InternalError` with its message and location, and prints nothing.
#[pyfunction]
fn panic(message: String) -> PyResult<()> {
    guarded(|| -> Result<(), NiasaError> { panic!("{message}") })
}

/// Validates a Dahl model; raises ParameterError.
#[pyfunction]
fn validate_dahl(sigma: f64, fc: f64, shape: f64) -> PyResult<()> {
    guarded(|| Dahl::new(sigma, fc, shape).map(|_| ()))
}

/// Validates a stage; raises ParameterError.
#[pyfunction]
fn validate_stage(stage: PyStage) -> PyResult<()> {
    guarded(|| niasa_core::Stage::from(&stage).validate())
}

/// Validates a controller; raises ParameterError.
#[pyfunction]
fn validate_controller(controller: PyController) -> PyResult<()> {
    guarded(|| Controller::from(&controller).validate())
}

/// Dahl friction force [N] along a position path [m], from force f0 [N] at path[0].
#[pyfunction]
fn dahl_force<'py>(
    py: Python<'py>,
    sigma: f64,
    fc: f64,
    shape: f64,
    path: PyReadonlyArray1<'py, f64>,
    f0: f64,
) -> PyResult<Bound<'py, PyArray1<f64>>> {
    let path = path.as_slice()?;
    let out = py.detach(|| guarded(|| Dahl::new(sigma, fc, shape)?.force_along_path(path, f0)))?;
    Ok(out.into_pyarray(py))
}

/// `(sse, bias)` arrays of `dahl_fit_costs`.
type CostsOut<'py> = PyResult<(Bound<'py, PyArray1<f64>>, Bound<'py, PyArray1<f64>>)>;

/// Fit costs of the Dahl model for many parameter rows `[sigma, fc, shape, r0]` (see
/// `niasa_core::friction::fit_costs`): returns `(sse [N²], bias [N])` arrays.
#[pyfunction]
fn dahl_fit_costs<'py>(
    py: Python<'py>,
    path: PyReadonlyArray1<'py, f64>,
    target: PyReadonlyArray1<'py, f64>,
    params: PyReadonlyArray2<'py, f64>,
) -> CostsOut<'py> {
    let (path, target) = (path.as_slice()?, target.as_slice()?);
    let cols = params.as_array().ncols();
    if cols != 4 {
        return guarded(|| {
            Err(NiasaError::Inconsistent {
                name: "params",
                reason: format!("{} columns, need 4 (sigma, fc, shape, r0)", cols),
            })
        });
    }
    let rows: Vec<[f64; 4]> = params
        .as_slice()?
        .chunks_exact(4)
        .map(|c| [c[0], c[1], c[2], c[3]])
        .collect();
    let costs = py.detach(|| guarded(|| friction::fit_costs(path, target, &rows)))?;
    let (sse, bias): (Vec<f64>, Vec<f64>) = costs.into_iter().unzip();
    Ok((sse.into_pyarray(py), bias.into_pyarray(py)))
}

fn sampled<'py>(
    py: Python<'py>,
    t: &[f64],
    f: impl Fn(f64) -> (f64, f64, f64),
) -> PyResult<Sampled<'py>> {
    let room = || guarded(|| niasa_core::error::buffer("t", t.len()));
    let (mut p, mut v, mut a) = (room()?, room()?, room()?);
    for &ti in t {
        let (pi, vi, ai) = f(ti);
        p.push(pi);
        v.push(vi);
        a.push(ai);
    }
    Ok((p.into_pyarray(py), v.into_pyarray(py), a.into_pyarray(py)))
}

/// A float64 numpy vector.
type Array<'py> = Bound<'py, PyArray1<f64>>;

/// Position, velocity and acceleration samples.
type Sampled<'py> = (Array<'py>, Array<'py>, Array<'py>);

/// Plans a point-to-point move: returns (duration [s], peak velocity [m/s], peak accel [m/s²]).
#[pyfunction]
#[pyo3(signature = (distance, accel, vmax=None, jerk=None))]
fn point_to_point_plan(
    distance: f64,
    accel: f64,
    vmax: Option<f64>,
    jerk: Option<f64>,
) -> PyResult<(f64, f64, f64)> {
    let m = guarded(|| PointToPoint::new(distance, accel, vmax, jerk))?;
    Ok((m.duration(), m.peak_velocity, m.peak_accel))
}

/// Samples a point-to-point move at times t [s]: (position, velocity, acceleration).
#[pyfunction]
#[pyo3(signature = (distance, accel, vmax, jerk, t))]
fn point_to_point_sample<'py>(
    py: Python<'py>,
    distance: f64,
    accel: f64,
    vmax: Option<f64>,
    jerk: Option<f64>,
    t: PyReadonlyArray1<'py, f64>,
) -> PyResult<Sampled<'py>> {
    let m = guarded(|| PointToPoint::new(distance, accel, vmax, jerk))?;
    sampled(py, t.as_slice()?, |x| m.sample(x))
}

/// Samples the decaying-sinusoid profile at times t [s]: (position, velocity, acceleration).
#[pyfunction]
fn decaying_sine_sample<'py>(
    py: Python<'py>,
    amplitude: f64,
    frequency: f64,
    decay: f64,
    duration: f64,
    t: PyReadonlyArray1<'py, f64>,
) -> PyResult<Sampled<'py>> {
    let s = guarded(|| DecayingSine::new(amplitude, frequency, decay, duration))?;
    sampled(py, t.as_slice()?, |x| s.sample(x))
}

/// Velocity and acceleration (central differences) and move end [s] of a position array [m]
/// sampled at `sample_rate` [Hz], held to `n` samples.
#[pyfunction]
fn reference_from_positions<'py>(
    py: Python<'py>,
    positions: PyReadonlyArray1<'py, f64>,
    n: usize,
    sample_rate: f64,
) -> PyResult<(Array<'py>, Array<'py>, Array<'py>, f64)> {
    let positions = positions.as_slice()?;
    let r = guarded(|| Reference::from_positions(positions, n, sample_rate))?;
    Ok((
        r.position.into_pyarray(py),
        r.velocity.into_pyarray(py),
        r.acceleration.into_pyarray(py),
        r.move_end,
    ))
}

/// Samples of a record of `duration` [s] at `sample_rate` [Hz], `round(duration *
/// sample_rate)` (ties to even, as Python's `round`), checked against the core's limit for
/// `channels` buffers: raises ParameterError naming `duration` beyond it.
#[pyfunction]
fn record_samples(duration: f64, sample_rate: f64, channels: usize) -> PyResult<usize> {
    guarded(|| {
        let n = (duration * sample_rate).round_ties_even();
        niasa_core::error::sample_count("duration", duration, "s", n, channels)
    })
}

/// A copy of `values` in a buffer allocated fallibly (MemoryError, not an abort).
fn copied(name: &'static str, values: &[f64]) -> PyResult<Vec<f64>> {
    let mut v = guarded(|| niasa_core::error::buffer(name, values.len()))?;
    v.extend_from_slice(values);
    Ok(v)
}

/// Runs one simulation; returns a dict of numpy arrays (SI units) and `move_end` [s].
#[pyfunction]
#[pyo3(signature = (stage, controller, position, velocity, acceleration, move_end, seed, start, injection=None))]
#[allow(clippy::too_many_arguments)]
fn simulate<'py>(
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
) -> PyResult<Bound<'py, PyDict>> {
    let stage = niasa_core::Stage::from(&stage);
    let controller = Controller::from(&controller);
    let reference = Reference {
        position: copied("reference", position.as_slice()?)?,
        velocity: copied("reference", velocity.as_slice()?)?,
        acceleration: copied("reference", acceleration.as_slice()?)?,
        move_end,
        injection: match &injection {
            Some(a) => copied("injection", a.as_slice()?)?,
            None => Vec::new(),
        },
    };
    let start = niasa_core::Start {
        position: start.position,
        velocity: start.velocity,
        friction: start.friction,
        friction_model: start.friction_model,
        integrator: start.integrator,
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
/// per tolerance [s], `in_position_noise` [m], `overshoot` [m], `peak_error` [m]; NaN where
/// undefined.
#[pyfunction]
#[allow(clippy::too_many_arguments)]
fn trace_metrics<'py>(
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
fn metrics_dict<'py, T: IntoPyObject<'py>>(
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

/// One chain of a batch, as the Python layer hands it over.
#[derive(FromPyObject)]
struct PyLane {
    controller: PyController,
    start: f64,
    targets: Vec<f64>,
    sigma: Vec<f64>,
    fc: Vec<f64>,
    recorded: Vec<bool>,
    seed: u64,
}

/// Runs a batch of chains of steps (see `niasa_core::chain`) in lock-step in one thread with
/// the interpreter released; returns, per chain, its recorded steps' metrics as a dict of
/// arrays (`settling`, `entry`: steps × tolerances [s]; `in_position_noise`, `overshoot`,
/// `peak_error`: per step [m]).
#[pyfunction]
#[allow(clippy::too_many_arguments)]
fn run_chains<'py>(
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
) -> PyResult<Vec<Bound<'py, PyDict>>> {
    let stage = niasa_core::Stage::from(&stage);
    let tolerances = tolerances.as_slice()?.to_vec();
    let mut chains = Vec::with_capacity(lanes.len());
    for lane in &lanes {
        let n = lane.targets.len();
        if lane.sigma.len() != n || lane.fc.len() != n || lane.recorded.len() != n {
            return Err(to_pyerr(NiasaError::Inconsistent {
                name: "steps",
                reason: "targets, sigma, fc and recorded must have one value per step".into(),
            }));
        }
        chains.push(Chain {
            start: lane.start,
            steps: (0..n)
                .map(|j| ChainStep {
                    target: lane.targets[j],
                    sigma: lane.sigma[j],
                    fc: lane.fc[j],
                    recorded: lane.recorded[j],
                })
                .collect(),
            step_move: StepMove {
                accel,
                vmax,
                jerk,
                record,
            },
            tolerances: tolerances.clone(),
            metrics: MetricSettings {
                in_position_tol,
                in_position_window,
            },
        });
    }
    let batch: Vec<(Controller, &Chain, u64)> = lanes
        .iter()
        .zip(&chains)
        .map(|(lane, chain)| (Controller::from(&lane.controller), chain, lane.seed))
        .collect();
    let results = py.detach(|| guarded(|| niasa_core::run_chains(&stage, &batch)))?;
    let ntol = tolerances.len();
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

/// The compiled core of niasa.
#[pymodule]
fn _core(m: &Bound<'_, PyModule>) -> PyResult<()> {
    install_panic_hook();
    m.add_function(wrap_pyfunction!(record_samples, m)?)?;
    m.add_function(wrap_pyfunction!(panic, m)?)?;
    m.add_function(wrap_pyfunction!(als130h, m)?)?;
    m.add_function(wrap_pyfunction!(validate_dahl, m)?)?;
    m.add_function(wrap_pyfunction!(validate_stage, m)?)?;
    m.add_function(wrap_pyfunction!(validate_controller, m)?)?;
    m.add_function(wrap_pyfunction!(dahl_force, m)?)?;
    m.add_function(wrap_pyfunction!(dahl_fit_costs, m)?)?;
    m.add_function(wrap_pyfunction!(point_to_point_plan, m)?)?;
    m.add_function(wrap_pyfunction!(point_to_point_sample, m)?)?;
    m.add_function(wrap_pyfunction!(decaying_sine_sample, m)?)?;
    m.add_function(wrap_pyfunction!(reference_from_positions, m)?)?;
    m.add_function(wrap_pyfunction!(simulate, m)?)?;
    m.add_function(wrap_pyfunction!(trace_metrics, m)?)?;
    m.add_function(wrap_pyfunction!(run_chains, m)?)?;
    m.add("__version__", env!("CARGO_PKG_VERSION"))?;
    Ok(())
}
