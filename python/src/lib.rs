//! Python bindings of the `wbc` crate: the extension module `wbc._wbc`.

use pyo3::prelude::*;

mod constraints_acceleration;
mod constraints_force;
mod constraints_velocity;
mod contacts;
mod convert;
mod errors;
mod kernels;
mod model;
mod qp;
mod stack;
mod tasks_acceleration;
mod tasks_velocity;

/// The compiled core of the `wbc` package.
#[pymodule]
fn _wbc(m: &Bound<'_, PyModule>) -> PyResult<()> {
    errors::register(m)?;
    model::register(m)?;
    qp::register(m)?;
    stack::register(m)?;
    tasks_velocity::register(m)?;
    constraints_velocity::register(m)?;
    tasks_acceleration::register(m)?;
    constraints_acceleration::register(m)?;
    constraints_force::register(m)?;
    Ok(())
}
