//! Conversion of the Python layer's objects into core structs.
//!
//! Family members (friction models, controllers) are dispatched on their declared `kind`
//! class attribute, never guessed from which attributes an object has; parameter names are
//! carried through unchanged, so a core error names the parameter as Python spells it.

use niasa_core::amplifier::Amplifier;
use niasa_core::control::{
    DisturbanceObserver, Dither, Drive, FrictionFeedforward, FrictionObserver, Higs, Npid,
    ResetMode, ResetPid, VariableGainIntegral,
};
use niasa_core::encoder::Encoder;
use niasa_core::{
    Controller, Dahl, Elastoplastic, FeedforwardTiming, Friction, GeneralizedMaxwellSlip, LuGre,
    MaxwellSlip, Niasa, Pid,
};
use numpy::{PyArray1, PyReadonlyArray2};
use pyo3::prelude::*;

use crate::errors::{guarded, to_pyerr};
use niasa_core::NiasaError;

/// A float64 numpy vector.
pub type Array<'py> = Bound<'py, PyArray1<f64>>;

/// The `kind` a family member declares.
fn kind(obj: &Bound<'_, PyAny>, family: &'static str) -> PyResult<String> {
    obj.getattr("kind")
        .and_then(|k| k.extract::<String>())
        .map_err(|_| {
            to_pyerr(NiasaError::Inconsistent {
                name: family,
                reason: format!(
                    "{} declares no kind",
                    obj.get_type()
                        .name()
                        .map_or_else(|_| "object".into(), |n| n.to_string())
                ),
            })
        })
}

/// An unknown `kind` of `family`.
fn unknown(family: &'static str, kind: &str) -> PyErr {
    to_pyerr(NiasaError::Inconsistent {
        name: family,
        reason: format!("unknown {family} kind {kind:?}"),
    })
}

/// A float attribute.
fn f(obj: &Bound<'_, PyAny>, name: &str) -> PyResult<f64> {
    obj.getattr(name)?.extract()
}

/// A friction model of the family, from its Python object.
pub struct PyFriction(pub Friction);

impl<'a, 'py> FromPyObject<'a, 'py> for PyFriction {
    type Error = PyErr;

    fn extract(obj: Borrowed<'a, 'py, PyAny>) -> PyResult<Self> {
        let obj = obj.to_owned();
        let model = match kind(&obj, "friction")?.as_str() {
            "Dahl" => Friction::Dahl(Dahl {
                sigma: f(&obj, "sigma")?,
                fc: f(&obj, "fc")?,
                shape: f(&obj, "shape")?,
            }),
            "LuGre" => Friction::LuGre(LuGre {
                sigma0: f(&obj, "sigma0")?,
                sigma1: f(&obj, "sigma1")?,
                sigma2: f(&obj, "sigma2")?,
                fc: f(&obj, "fc")?,
                fs: f(&obj, "fs")?,
                vs: f(&obj, "vs")?,
            }),
            "MaxwellSlip" => {
                let k: Vec<f64> = obj.getattr("stiffness")?.extract()?;
                let s: Vec<f64> = obj.getattr("slip_force")?.extract()?;
                Friction::MaxwellSlip(guarded(|| MaxwellSlip::new(&k, &s))?)
            }
            "Elastoplastic" => Friction::Elastoplastic(Elastoplastic {
                sigma0: f(&obj, "sigma0")?,
                sigma1: f(&obj, "sigma1")?,
                sigma2: f(&obj, "sigma2")?,
                fc: f(&obj, "fc")?,
                fs: f(&obj, "fs")?,
                vs: f(&obj, "vs")?,
                z_ba: f(&obj, "z_ba")?,
            }),
            "GeneralizedMaxwellSlip" => {
                let k: Vec<f64> = obj.getattr("stiffness")?.extract()?;
                let s: Vec<f64> = obj.getattr("slip_force")?.extract()?;
                let (sigma1, sigma2, vs) = (f(&obj, "sigma1")?, f(&obj, "sigma2")?, f(&obj, "vs")?);
                let (ratio, attraction) = (f(&obj, "fs_ratio")?, f(&obj, "attraction")?);
                Friction::GeneralizedMaxwellSlip(guarded(|| {
                    GeneralizedMaxwellSlip::new(&k, &s, sigma1, sigma2, vs, ratio, attraction)
                })?)
            }
            other => return Err(unknown("friction", other)),
        };
        Ok(PyFriction(model))
    }
}

/// A PID, from its Python object.
fn pid(obj: &Bound<'_, PyAny>) -> PyResult<Pid> {
    let timing: String = obj.getattr("feedforward_timing")?.extract()?;
    Ok(Pid {
        kp: f(obj, "kp")?,
        ki: f(obj, "ki")?,
        kd: f(obj, "kd")?,
        derivative_cutoff: obj.getattr("derivative_cutoff")?.extract()?,
        kvff: f(obj, "kvff")?,
        kaff: f(obj, "kaff")?,
        feedforward_timing: guarded(|| FeedforwardTiming::parse(&timing))?,
    })
}

/// A controller of the family, from its Python object.
pub struct PyController(pub Controller);

impl<'a, 'py> FromPyObject<'a, 'py> for PyController {
    type Error = PyErr;

    fn extract(obj: Borrowed<'a, 'py, PyAny>) -> PyResult<Self> {
        let obj = obj.to_owned();
        let c = match kind(&obj, "controller")?.as_str() {
            "Pid" => Controller::Pid(pid(&obj)?),
            "Niasa" => Controller::Niasa(Niasa {
                pid: pid(&obj.getattr("pid")?)?,
                tau_d: f(&obj, "tau_d")?,
                sigma_hat: f(&obj, "sigma_hat")?,
                fc_hat: f(&obj, "fc_hat")?,
                shape: f(&obj, "shape")?,
            }),
            "FrictionFeedforward" => {
                let drive: String = obj.getattr("drive")?.extract()?;
                Controller::FrictionFeedforward(FrictionFeedforward {
                    pid: pid(&obj.getattr("pid")?)?,
                    model: obj.getattr("model")?.extract::<PyFriction>()?.0,
                    drive: match drive.as_str() {
                        "measured" => Drive::Measured,
                        "reference" => Drive::Reference,
                        other => {
                            return Err(to_pyerr(NiasaError::Inconsistent {
                                name: "drive",
                                reason: format!(
                                    "{other:?} is not one of \"measured\", \"reference\""
                                ),
                            }))
                        }
                    },
                })
            }
            "DisturbanceObserver" => Controller::DisturbanceObserver(DisturbanceObserver {
                pid: pid(&obj.getattr("pid")?)?,
                mass: f(&obj, "mass")?,
                bandwidth_hz: f(&obj, "bandwidth_hz")?,
                integral: f(&obj, "integral")?,
                q_order: obj.getattr("q_order")?.extract()?,
                proper: obj.getattr("proper")?.extract()?,
            }),
            "ResetPid" => {
                let mode: String = obj.getattr("mode")?.extract()?;
                Controller::ResetPid(ResetPid {
                    pid: pid(&obj.getattr("pid")?)?,
                    band: f(&obj, "band")?,
                    mode: guarded(|| ResetMode::parse(&mode))?,
                    dwell: f(&obj, "dwell")?,
                    fraction: f(&obj, "fraction")?,
                })
            }
            "VariableGainIntegral" => Controller::VariableGainIntegral(VariableGainIntegral {
                pid: pid(&obj.getattr("pid")?)?,
                band: f(&obj, "band")?,
                gain: f(&obj, "gain")?,
            }),
            "Dither" => Controller::Dither(Dither {
                pid: pid(&obj.getattr("pid")?)?,
                amplitude: f(&obj, "amplitude")?,
                frequency_hz: f(&obj, "frequency_hz")?,
                off_band: f(&obj, "off_band")?,
                off_hold: f(&obj, "off_hold")?,
                fade: f(&obj, "fade")?,
            }),
            "Npid" => Controller::Npid(Npid {
                pid: pid(&obj.getattr("pid")?)?,
                band: f(&obj, "band")?,
                gain: f(&obj, "gain")?,
            }),
            "FrictionObserver" => Controller::FrictionObserver(FrictionObserver {
                pid: pid(&obj.getattr("pid")?)?,
                model: match obj.getattr("model")?.extract::<PyFriction>()?.0 {
                    Friction::MaxwellSlip(m) => m,
                    _ => {
                        return Err(to_pyerr(NiasaError::Inconsistent {
                            name: "model",
                            reason: "the friction observer's model must be a MaxwellSlip".into(),
                        }))
                    }
                },
                gain: f(&obj, "gain")?,
            }),
            "Higs" => Controller::Higs(Higs {
                pid: pid(&obj.getattr("pid")?)?,
                omega_h: f(&obj, "omega_h")?,
                k_h: f(&obj, "k_h")?,
                band: f(&obj, "band")?,
            }),
            other => return Err(unknown("controller", other)),
        };
        Ok(PyController(c))
    }
}

/// A stage, from the Python `Stage`'s fields.
#[derive(FromPyObject)]
pub struct PyStage {
    mass: f64,
    friction: Option<PyFriction>,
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
    mode: Option<PyMode>,
}

/// A structural mode, from the Python `Mode`'s fields.
#[derive(FromPyObject)]
pub struct PyMode {
    frequency_hz: f64,
    damping: f64,
    mass_ratio: f64,
}

impl From<&PyStage> for niasa_core::Stage {
    fn from(s: &PyStage) -> Self {
        niasa_core::Stage {
            mass: s.mass,
            friction: s.friction.as_ref().map(|f| f.0),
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
            mode: s.mode.as_ref().map(|m| niasa_core::Mode {
                frequency_hz: m.frequency_hz,
                damping: m.damping,
                mass_ratio: m.mass_ratio,
            }),
        }
    }
}

/// The initial state of a simulation, from the Python `Start`.
#[derive(FromPyObject)]
pub struct PyStart {
    position: Option<f64>,
    velocity: f64,
    friction: f64,
    friction_model: f64,
    integrator: f64,
}

impl From<&PyStart> for niasa_core::Start {
    fn from(s: &PyStart) -> Self {
        niasa_core::Start {
            position: s.position,
            velocity: s.velocity,
            friction: s.friction,
            friction_model: s.friction_model,
            integrator: s.integrator,
        }
    }
}

/// The rows of an `(n, N)` float array named `name` whose columns are `columns`.
pub fn rows<const N: usize>(
    a: &PyReadonlyArray2<'_, f64>,
    name: &'static str,
    columns: &str,
) -> PyResult<Vec<[f64; N]>> {
    let view = a.as_array();
    if view.ncols() != N {
        return Err(to_pyerr(NiasaError::Inconsistent {
            name,
            reason: format!("{} columns, need {N} ({columns})", view.ncols()),
        }));
    }
    let mut out = guarded(|| niasa_core::error::buffer(name, view.nrows()))?;
    out.extend(
        view.rows()
            .into_iter()
            .map(|r| std::array::from_fn(|k| r[k])),
    );
    Ok(out)
}

/// A copy of `values` in a buffer allocated fallibly (MemoryError, not an abort).
pub fn copied(name: &'static str, values: &[f64]) -> PyResult<Vec<f64>> {
    let mut v = guarded(|| niasa_core::error::buffer(name, values.len()))?;
    v.extend_from_slice(values);
    Ok(v)
}
