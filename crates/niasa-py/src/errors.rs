//! The one mapping from core errors to Python exceptions, and the guard around core calls.
//!
//! Core errors become the classes of `niasa.errors` (imported once by pyo3), through one
//! `From<CoreError> for PyErr`; a panic in the core is caught and raised as
//! `niasa.errors.InternalError` with its message and location, never as an abort.

use std::cell::RefCell;
use std::panic::{catch_unwind, AssertUnwindSafe};

use niasa_core::NiasaError;
use pyo3::prelude::*;

pyo3::import_exception!(niasa.errors, ParameterError);
pyo3::import_exception!(niasa.errors, DivergenceError);
pyo3::import_exception!(niasa.errors, InternalError);

/// A core error on its way to Python.
pub struct CoreError(pub NiasaError);

impl From<NiasaError> for CoreError {
    fn from(e: NiasaError) -> Self {
        CoreError(e)
    }
}

impl From<CoreError> for PyErr {
    fn from(CoreError(e): CoreError) -> PyErr {
        let message = e.to_string();
        match e {
            NiasaError::InvalidParameter { name, .. }
            | NiasaError::Inconsistent { name, .. }
            | NiasaError::TooLarge { name, .. } => ParameterError::new_err((message, name)),
            NiasaError::Diverged { time, sample, .. } => {
                DivergenceError::new_err((message, time, sample))
            }
            NiasaError::OutOfMemory { .. } => pyo3::exceptions::PyMemoryError::new_err(message),
        }
    }
}

/// A core error as a Python exception.
pub fn to_pyerr(e: NiasaError) -> PyErr {
    CoreError(e).into()
}

thread_local! {
    /// The last panic of this thread inside [`guarded`]: message and location.
    static PANIC: RefCell<Option<String>> = const { RefCell::new(None) };
}

/// Installed once at import: a panic is recorded for [`guarded`] to raise as `InternalError`
/// (message and location), instead of being printed to stderr with a backtrace.
pub fn install_panic_hook() {
    std::panic::set_hook(Box::new(|info| {
        PANIC.with(|p| *p.borrow_mut() = Some(info.to_string()));
    }));
}

/// Runs core code, turning errors into Python exceptions and a panic into `InternalError`.
pub fn guarded<T>(f: impl FnOnce() -> Result<T, NiasaError>) -> PyResult<T> {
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
            Err(InternalError::new_err(format!(
                "internal error in niasa-core: {msg}"
            )))
        }
    }
}

/// Panics inside the core's guard with `message`: for the test that a panic becomes
/// `InternalError` with its message and location, and prints nothing.
#[pyfunction]
pub fn panic(message: String) -> PyResult<()> {
    guarded(|| -> Result<(), NiasaError> { panic!("{message}") })
}
