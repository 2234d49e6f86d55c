//! Library errors as Python exceptions, and the library's warnings as Python warnings.
//!
//! Bad arguments raise `ValueError` with the library's one-line message (`error::Error`'s Display, the
//! same line the CLI prints, with the Python argument's name where the CLI names its flag); files that
//! cannot be read or written raise `OSError` with the same line.

use drop_undistort::Error;
use pyo3::exceptions::{PyOSError, PyUserWarning, PyValueError};
use pyo3::prelude::*;
use std::ffi::CString;

/// The Python exception of a library error.
pub fn to_py(error: Error) -> PyErr {
    match error {
        Error::ImageRead { .. } | Error::ImageWrite { .. } => PyOSError::new_err(error.to_string()),
        _ => PyValueError::new_err(error.to_string()),
    }
}

/// `ValueError("{what}: {reason} (got {value})")`, the library's message for a bad parameter.
pub fn invalid(what: &str, value: impl ToString, reason: impl Into<String>) -> PyErr {
    to_py(Error::invalid(what, value, reason))
}

/// `error` as a `ValueError` naming the Python argument `what` where the library named its own parameter
/// (`drop radius: must be ...` becomes `radius: must be ...`), its value and reason kept once.
pub fn renamed(what: &str, error: Error) -> PyErr {
    match error {
        Error::InvalidParameter { value, reason, .. } => {
            to_py(Error::InvalidParameter { what: what.into(), value, reason })
        }
        other => to_py(other),
    }
}

/// Issues each message as a `UserWarning` from the caller's line.
pub fn warn_all(py: Python<'_>, messages: &[String]) -> PyResult<()> {
    let category = py.get_type::<PyUserWarning>();
    for message in messages {
        let text = CString::new(message.replace('\0', " ")).unwrap_or_default();
        PyErr::warn(py, &category, &text, 1)?;
    }
    Ok(())
}
