//! Reference profiles: planning and sampling point-to-point moves and the identification
//! profile, position arrays with their derivatives, and record lengths.

use niasa_core::{DecayingSine, PointToPoint, Reference};
use numpy::{IntoPyArray, PyReadonlyArray1};
use pyo3::prelude::*;

use crate::convert::Array;
use crate::errors::guarded;

fn sampled<'py>(
    py: Python<'py>,
    t: &[f64],
    mut f: impl FnMut(f64) -> (f64, f64, f64),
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

/// Position, velocity and acceleration samples.
type Sampled<'py> = (Array<'py>, Array<'py>, Array<'py>);

/// The move of `distance` \[m\] at the limits `accel` \[m/s²\], `vmax` \[m/s\], `jerk` \[m/s³\],
/// `snap` \[m/s⁴\] (the last three optional).
fn planned(
    distance: f64,
    accel: f64,
    vmax: Option<f64>,
    jerk: Option<f64>,
    snap: Option<f64>,
) -> PyResult<PointToPoint> {
    guarded(|| {
        let m = PointToPoint::new(distance, accel, vmax, jerk)?;
        match snap {
            Some(s) => m.snap_limited(s),
            None => Ok(m),
        }
    })
}

/// Plans a point-to-point move: returns (duration \[s\], peak velocity \[m/s\], peak accel \[m/s²\]).
#[pyfunction]
#[pyo3(signature = (distance, accel, vmax=None, jerk=None, snap=None))]
pub fn point_to_point_plan(
    distance: f64,
    accel: f64,
    vmax: Option<f64>,
    jerk: Option<f64>,
    snap: Option<f64>,
) -> PyResult<(f64, f64, f64)> {
    let m = planned(distance, accel, vmax, jerk, snap)?;
    Ok((m.duration(), m.peak_velocity, m.peak_accel))
}

/// Samples a point-to-point move at times t \[s\]: (position, velocity, acceleration, jerk).
#[pyfunction]
#[pyo3(signature = (distance, accel, vmax, jerk, t, snap=None))]
pub fn point_to_point_sample<'py>(
    py: Python<'py>,
    distance: f64,
    accel: f64,
    vmax: Option<f64>,
    jerk: Option<f64>,
    t: PyReadonlyArray1<'py, f64>,
    snap: Option<f64>,
) -> PyResult<(Array<'py>, Array<'py>, Array<'py>, Array<'py>)> {
    let m = planned(distance, accel, vmax, jerk, snap)?;
    let t = t.as_slice()?;
    let mut jerks = guarded(|| niasa_core::error::buffer("t", t.len()))?;
    let (p, v, a) = sampled(py, t, |x| {
        let [p, v, a, j] = m.sample_jerk(x);
        jerks.push(j);
        (p, v, a)
    })?;
    Ok((p, v, a, jerks.into_pyarray(py)))
}

/// Samples the decaying-sinusoid profile at times t \[s\]: (position, velocity, acceleration).
#[pyfunction]
pub fn decaying_sine_sample<'py>(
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

/// Velocity and acceleration (central differences) and move end \[s\] of a position array \[m\]
/// sampled at `sample_rate` \[Hz\], held to `n` samples.
#[pyfunction]
pub fn reference_from_positions<'py>(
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

/// Samples of a record of `duration` \[s\] at `sample_rate` \[Hz\], `round(duration *
/// sample_rate)` (ties to even, as Python's `round`), checked against the core's limit for
/// `channels` buffers: raises ParameterError naming `duration` beyond it.
#[pyfunction]
pub fn record_samples(duration: f64, sample_rate: f64, channels: usize) -> PyResult<usize> {
    guarded(|| {
        let n = (duration * sample_rate).round_ties_even();
        niasa_core::error::sample_count("duration", duration, "s", n, channels)
    })
}
