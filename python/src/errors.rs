//! The Python exceptions of `wbc`: every error is a `ValueError` subclass carrying the message
//! of the Rust error it came from.

use pyo3::create_exception;
use pyo3::exceptions::PyValueError;
use pyo3::prelude::*;

create_exception!(
    _wbc,
    WbcError,
    PyValueError,
    "Base class of every error raised by wbc (a ValueError)."
);

create_exception!(
    _wbc,
    SolverError,
    WbcError,
    "A priority level of a hierarchical solver could not be solved (infeasible, iteration limit, numerical failure)."
);

/// Convert any displayable Rust error into a `WbcError` with its message.
pub fn to_py_err(e: impl std::fmt::Display) -> PyErr {
    WbcError::new_err(e.to_string())
}

pub fn register(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add("WbcError", m.py().get_type::<WbcError>())?;
    m.add("SolverError", m.py().get_type::<SolverError>())?;
    Ok(())
}
