//! The boilerplate every task and constraint class shares: build a leaf on a kernel (updated
//! once from its `wbc.Model`, so its rows are readable at once) and reach the kernel's
//! type-specific setters from the Python object.

use nalgebra::DVector;
use pyo3::prelude::*;

use wbc::constraints::{Constraint, ConstraintKernel};
use wbc::tasks::{Task, TaskKernel};

use crate::convert::{check_finite, py_to_vec};
use crate::errors::{to_py_err, WbcError};
use crate::model::PyModel;
use crate::stack::{variable_or_identity, PyAffineHelper, PyConstraint, PyTask};

/// A leaf task named `name` running `kernel` on `variable` (default: `x` itself, of the
/// kernel's variable size), updated once from `model`.
pub(crate) fn new_task(
    model: &Bound<'_, PyModel>,
    name: &str,
    kernel: impl TaskKernel,
    variable: Option<PyAffineHelper>,
) -> PyResult<PyTask> {
    let n = kernel.variable_size();
    let task =
        Task::new(name, Box::new(kernel), variable_or_identity(variable, n)).map_err(to_py_err)?;
    let base = PyTask::leaf(task, Some(model.clone().unbind()));
    {
        let mut guard = model.borrow_mut();
        let PyModel { model, data } = &mut *guard;
        base.inner.update(model, data).map_err(to_py_err)?;
    }
    Ok(base)
}

/// A leaf constraint named `name` running `kernel` on `variable` (default: `x` itself, of the
/// kernel's variable size), updated once from `model`.
pub(crate) fn new_constraint(
    model: &Bound<'_, PyModel>,
    name: &str,
    kernel: impl ConstraintKernel,
    variable: Option<PyAffineHelper>,
) -> PyResult<PyConstraint> {
    let n = kernel.variable_size();
    let c = Constraint::new(name, Box::new(kernel), variable_or_identity(variable, n))
        .map_err(to_py_err)?;
    updated_leaf(model, c)
}

/// The constraint object of `c`, updated once from `model`.
pub(crate) fn updated_leaf(
    model: &Bound<'_, PyModel>,
    mut c: Constraint,
) -> PyResult<PyConstraint> {
    {
        let mut guard = model.borrow_mut();
        let PyModel { model, data } = &mut *guard;
        c.update(model, data).map_err(to_py_err)?;
    }
    Ok(PyConstraint::leaf(c, Some(model.clone().unbind())))
}

fn wrong_kernel(what: &str) -> PyErr {
    WbcError::new_err(format!(
        "internal error: the {what}'s kernel has another type"
    ))
}

/// Run `f` on the task's kernel of type `K`.
pub(crate) fn task_kernel<K: TaskKernel, R>(
    task: &PyTask,
    f: impl FnOnce(&mut K) -> R,
) -> PyResult<R> {
    task.inner
        .with_leaf(|t| t.kernel_as::<K>().map(f))
        .map_err(to_py_err)?
        .ok_or_else(|| wrong_kernel("task"))
}

/// Run the fallible `f` on the task's kernel of type `K`.
pub(crate) fn try_task_kernel<K: TaskKernel, R>(
    task: &PyTask,
    f: impl FnOnce(&mut K) -> Result<R, wbc::WbcError>,
) -> PyResult<R> {
    task_kernel(task, f)?.map_err(to_py_err)
}

/// Run `f` on the constraint's kernel of type `K`.
pub(crate) fn constraint_kernel<K: ConstraintKernel, R>(
    c: &PyConstraint,
    f: impl FnOnce(&mut K) -> R,
) -> PyResult<R> {
    c.inner
        .with_leaf(|c| c.kernel_as::<K>().map(f))
        .map_err(to_py_err)?
        .ok_or_else(|| wrong_kernel("constraint"))
}

/// Run the fallible `f` on the constraint's kernel of type `K`.
pub(crate) fn try_constraint_kernel<K: ConstraintKernel, R>(
    c: &PyConstraint,
    f: impl FnOnce(&mut K) -> Result<R, wbc::WbcError>,
) -> PyResult<R> {
    constraint_kernel(c, f)?.map_err(to_py_err)
}

/// A vector of exactly `n` finite entries, or zeros when absent.
pub(crate) fn vector_or_zeros(
    obj: Option<&Bound<'_, PyAny>>,
    what: &str,
    n: usize,
) -> PyResult<DVector<f64>> {
    let v = match obj {
        Some(o) => py_to_vec(o, what)?,
        None => return Ok(DVector::zeros(n)),
    };
    if v.len() != n {
        return Err(WbcError::new_err(format!(
            "{what} must have {n} entries, got {}",
            v.len()
        )));
    }
    check_finite(what, v.as_slice())?;
    Ok(v)
}

/// An optional vector (`None` when absent).
pub(crate) fn optional_vec(
    obj: Option<&Bound<'_, PyAny>>,
    what: &str,
) -> PyResult<Option<DVector<f64>>> {
    obj.map(|o| py_to_vec(o, what)).transpose()
}
