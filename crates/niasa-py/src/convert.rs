//! Conversion of the Python layer's objects into core structs, through one bridge.
//!
//! A parameter object (stage, friction model, controller) is read from the dict its
//! `to_dict()` returns (fields plus a `kind` key naming its class, nested objects as nested
//! dicts); a plain dataclass (`Start`) from its fields (`dataclasses.asdict`). The dict is
//! deserialised by `pythonize` into the core struct, whose serde declaration (the `serde`
//! feature of niasa-core) is the only place the fields are named: family enums are tagged by
//! `kind`, so a member is dispatched on the class it declares, never guessed from its fields.
//! Values are validated by the core afterwards, so a core error names the parameter as Python
//! spells it.

use niasa_core::NiasaError;
use numpy::{PyArray1, PyReadonlyArray2};
use pyo3::prelude::*;
use serde::de::DeserializeOwned;

use crate::errors::{guarded, to_pyerr, ParameterError};

/// A float64 numpy vector.
pub type Array<'py> = Bound<'py, PyArray1<f64>>;

/// A core struct read from its Python object by the bridge.
pub struct Declared<T>(pub T);

/// What a converted object is called in an error (the parameter it is passed as).
pub trait Named {
    /// The parameter name.
    const NAME: &'static str;
}

impl Named for niasa_core::Friction {
    const NAME: &'static str = "friction";
}

impl Named for niasa_core::Controller {
    const NAME: &'static str = "controller";
}

impl Named for niasa_core::Stage {
    const NAME: &'static str = "stage";
}

impl Named for niasa_core::Start {
    const NAME: &'static str = "start";
}

/// A friction model of the family, from its Python object.
pub type PyFriction = Declared<niasa_core::Friction>;
/// A controller of the family, from its Python object.
pub type PyController = Declared<niasa_core::Controller>;
/// A stage, from the Python `Stage`.
pub type PyStage = Declared<niasa_core::Stage>;
/// The initial state of a simulation, from the Python `Start`.
pub type PyStart = Declared<niasa_core::Start>;

/// The plain dict of `obj`: its `to_dict()`, or the fields of a plain dataclass.
fn plain<'py>(obj: &Bound<'py, PyAny>) -> PyResult<Bound<'py, PyAny>> {
    match obj.getattr(pyo3::intern!(obj.py(), "to_dict")) {
        Ok(to_dict) => to_dict.call0(),
        Err(_) => obj
            .py()
            .import("dataclasses")?
            .getattr("asdict")?
            .call1((obj,)),
    }
}

impl<'a, 'py, T: DeserializeOwned + Named> FromPyObject<'a, 'py> for Declared<T> {
    type Error = PyErr;

    fn extract(obj: Borrowed<'a, 'py, PyAny>) -> PyResult<Self> {
        let obj = obj.to_owned();
        let refused = |reason: String| {
            to_pyerr(NiasaError::Inconsistent {
                name: T::NAME,
                reason,
            })
        };
        let dict = plain(&obj).map_err(|_| {
            refused(format!(
                "a {} is not a niasa parameter object (no to_dict)",
                obj.get_type()
                    .name()
                    .map_or_else(|_| "object".into(), |n| n.to_string())
            ))
        })?;
        let mut de = pythonize::Depythonizer::from_object(&dict);
        serde_path_to_error::deserialize::<_, T>(&mut de)
            .map(Declared)
            .map_err(|e| refused_field::<T>(&e))
    }
}

/// A field the bridge could not read, as a `ParameterError` naming it: `parameter` is the
/// object's name and the field's path as Python spells them (`"controller.pid.kp"`; the
/// object's name alone when the dict itself is wrong, e.g. an unknown `kind`).
fn refused_field<T: Named>(e: &serde_path_to_error::Error<pythonize::PythonizeError>) -> PyErr {
    let path = e.path().to_string();
    let parameter = if path.is_empty() || path == "." {
        T::NAME.to_string()
    } else {
        format!("{}.{path}", T::NAME)
    };
    ParameterError::new_err((format!("invalid {parameter}: {}", e.inner()), parameter))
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
