//! Library errors as Python exceptions, with the library's message unchanged: an operating
//! system error is an `OSError` (`FileNotFoundError` for a missing file), everything else a
//! `skelfix.SkelfixError` (a `ValueError`).

use pyo3::exceptions::{PyFileNotFoundError, PyOSError, PyValueError};
use pyo3::prelude::*;

pyo3::create_exception!(
    skelfix,
    SkelfixError,
    PyValueError,
    "An input skelfix cannot use: the message names the value and where (file, line, frame, joint)."
);

pub fn to_py(e: skelfix::Error) -> PyErr {
    match &e {
        skelfix::Error::Io { error, .. } if error.kind() == std::io::ErrorKind::NotFound => {
            PyFileNotFoundError::new_err(e.to_string())
        }
        skelfix::Error::Io { .. } => PyOSError::new_err(e.to_string()),
        _ => SkelfixError::new_err(e.to_string()),
    }
}

/// A library value (a serde struct) as Python objects, through its JSON form (NaN becomes
/// None, as in the CLI's `--json` output).
pub fn to_python<'py, T: serde::Serialize>(py: Python<'py>, v: &T) -> PyResult<Bound<'py, PyAny>> {
    let text = serde_json::to_string(v)
        .map_err(|e| SkelfixError::new_err(format!("serialising a result: {e}")))?;
    py.import("json")?.call_method1("loads", (text,))
}
