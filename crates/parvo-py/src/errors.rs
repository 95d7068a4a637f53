//! Library errors as Python exceptions.

use pyo3::exceptions::{
    PyFileNotFoundError, PyKeyboardInterrupt, PyOSError, PyPermissionError, PyValueError,
};
use pyo3::PyErr;

/// A library error as the Python exception of its category, with the
/// library's message: `OSError` for files that cannot be read or written,
/// `ValueError` for everything else (parameters, scenes, limits, decoding,
/// unsupported formats). A missing file is `FileNotFoundError`, a file that
/// may not be read `PermissionError` (both `OSError`s).
pub(crate) fn py_err(e: parvo::Error) -> PyErr {
    let msg = e.to_string();
    match e {
        parvo::Error::Io { source, .. } => match source.kind() {
            std::io::ErrorKind::NotFound => PyFileNotFoundError::new_err(msg),
            std::io::ErrorKind::PermissionDenied => PyPermissionError::new_err(msg),
            _ => PyOSError::new_err(msg),
        },
        parvo::Error::Encoding { .. } => PyOSError::new_err(msg),
        parvo::Error::Cancelled => PyKeyboardInterrupt::new_err(msg),
        _ => PyValueError::new_err(msg),
    }
}

/// A `ValueError` with `msg`.
pub(crate) fn value_err(msg: impl Into<String>) -> PyErr {
    PyValueError::new_err(msg.into())
}
