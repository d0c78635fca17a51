//! TEMPORARY stand-in (replaced by the model branch on merge).
use pyo3::prelude::*;

#[pyclass(name = "Model", module = "wbc")]
pub struct PyModel {
    pub model: wbc::model::Model,
    pub data: wbc::model::Data,
}

pub fn register(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add_class::<PyModel>()?;
    Ok(())
}
