//! TEMPORARY stand-in (replaced by the qp branch on merge).
use pyo3::prelude::*;
use wbc::solvers::backend::QpStatus;
use wbc::solvers::ihqp::BackendFactory;

pub fn backend_factory(name: &str) -> PyResult<Box<BackendFactory>> {
    Err(crate::errors::WbcError::new_err(format!(
        "no backend {name}"
    )))
}

pub fn status_name(s: QpStatus) -> String {
    format!("{s:?}")
}

pub fn register(_m: &Bound<'_, PyModule>) -> PyResult<()> {
    Ok(())
}
