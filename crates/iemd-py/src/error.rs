//! The one mapping of Rust errors to Python exceptions.

use pyo3::PyErr;
use pyo3::exceptions::{PyOSError, PyRuntimeError, PyTypeError, PyValueError};

/// An error on its way to Python.
pub struct Error(PyErr);

impl From<Error> for PyErr {
    fn from(e: Error) -> PyErr {
        e.0
    }
}

/// Every `iemd_core` error but two is about a value the caller gave (the
/// samples, an option, a push after `finish`): `ValueError`, with the core's
/// message; a failing temporary file is an `OSError`, and a stream's output
/// block too small is the binding's own fault (it sizes that block), a
/// `RuntimeError`. Listed one by one so that a new variant has to be placed
/// here.
impl From<iemd_core::Error> for Error {
    fn from(e: iemd_core::Error) -> Self {
        use iemd_core::Error as E;
        let msg = e.to_string();
        Error(match e {
            E::EmptyInput
            | E::TooShort { .. }
            | E::NonFinite { .. }
            | E::Gap { .. }
            | E::SampleRate(_)
            | E::AxisLength { .. }
            | E::Config { .. }
            | E::NoiseModel { .. }
            | E::NoiseMismatch { .. }
            | E::SampleWidth { .. }
            | E::StreamFinished => PyValueError::new_err(msg),
            E::OutputTooSmall { .. } => PyRuntimeError::new_err(format!("internal failure: {msg}")),
            // The temporary IMF file of a long record: the system's fault
            // (a full disk), as Python reports such failures.
            E::TempFile(_) => PyOSError::new_err(msg),
        })
    }
}

/// A configuration that does not map onto `Config`: a field of the wrong type
/// or an unknown field is a `TypeError` (as a wrong keyword argument is); any
/// other bad value (an unknown stop rule name, a missing parameter) a `ValueError`.
impl From<serde_json::Error> for Error {
    fn from(e: serde_json::Error) -> Self {
        let msg = format!("invalid options: {e}");
        let s = e.to_string();
        Error(
            if s.starts_with("invalid type") || s.starts_with("unknown field") {
                PyTypeError::new_err(msg)
            } else {
                PyValueError::new_err(msg)
            },
        )
    }
}
