//! Rust errors and panics as Python exceptions.
//!
//! - a bad scenario value, an unparsable scenario, a table of another scenario or a malformed
//!   table, a phase that does not exist, bad options: `ValueError`, with the library's message
//!   (it names the field and its valid range, or the file and both hashes);
//! - a file that does not exist: `FileNotFoundError`; any other I/O failure or an output path
//!   skyhaul will not write: `OSError`;
//! - the GPU backend unavailable: `RuntimeError`; an interrupt: `KeyboardInterrupt`;
//! - a panic (a bug): `RuntimeError` naming it, never an unwind into the interpreter.

use std::panic::{catch_unwind, AssertUnwindSafe};

use pyo3::exceptions::{
    PyFileNotFoundError, PyKeyboardInterrupt, PyMemoryError, PyOSError, PyRuntimeError,
    PyValueError,
};
use pyo3::PyErr;
use pyo3::PyResult;

use skyhaul::Error;

/// The innermost error of an `InFile` chain: what decides the exception's type.
fn innermost(e: &Error) -> &Error {
    match e {
        Error::InFile { inner, .. } => innermost(inner),
        other => other,
    }
}

/// The Python exception of a library error; the message is the library's whole chain.
pub fn to_py(e: Error) -> PyErr {
    let msg = e.to_string();
    match innermost(&e) {
        Error::Io { err, .. } if err.kind() == std::io::ErrorKind::NotFound => {
            PyFileNotFoundError::new_err(msg)
        }
        Error::Io { .. } | Error::Output { .. } => PyOSError::new_err(msg),
        Error::Gpu(_) => PyRuntimeError::new_err(msg),
        Error::OutOfMemory { .. } => PyMemoryError::new_err(msg),
        Error::Interrupted { .. } => PyKeyboardInterrupt::new_err(msg),
        _ => PyValueError::new_err(msg),
    }
}

/// Runs `f`, turning a panic into a `RuntimeError`: the bindings' calls all go through here.
pub fn guard<T>(f: impl FnOnce() -> PyResult<T>) -> PyResult<T> {
    match catch_unwind(AssertUnwindSafe(f)) {
        Ok(r) => r,
        Err(payload) => {
            let what = payload
                .downcast_ref::<&str>()
                .map(|s| s.to_string())
                .or_else(|| payload.downcast_ref::<String>().cloned())
                .unwrap_or_else(|| "unknown panic".into());
            Err(PyRuntimeError::new_err(format!(
                "skyhaul internal error (a bug; please report it): {what}"
            )))
        }
    }
}
