//! Python bindings of the `wbc` crate: the extension module `wbc._wbc`.
//!
//! The modules mirror the crate: `model`, `variables`, `tasks::{generic, velocity,
//! acceleration}`, `constraints::{generic, task_to_constraint, velocity, acceleration,
//! force}`, `stack`, `solvers`, `batch`, `contact`; `convert` is the one numpy <-> nalgebra converter,
//! `errors` the exception classes, `signature` the constructor signature rule and the
//! `py_methods!` binding entry, `delegate` the methods that only call the kernel.

use pyo3::prelude::*;

#[macro_use]
mod signature;

mod batch;
mod constraints;
mod contact;
mod convert;
mod delegate;
mod errors;
mod model;
mod mujoco;
mod solvers;
mod stack;
mod tasks;
mod variables;

/// The compiled core of the `wbc` package.
#[pymodule]
fn _wbc(m: &Bound<'_, PyModule>) -> PyResult<()> {
    errors::register(m)?;
    model::register(m)?;
    variables::register(m)?;
    tasks::register(m)?;
    constraints::register(m)?;
    stack::register(m)?;
    solvers::register(m)?;
    m.add_function(wrap_pyfunction!(batch::solve_all, m)?)?;
    Ok(())
}
