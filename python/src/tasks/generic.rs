//! `wbc.tasks.GenericTask`: constant rows (`wbc::tasks::generic`).

use pyo3::prelude::*;

use wbc::model::Data;
use wbc::tasks::generic::GenericTask;
use wbc::tasks::Task;

use crate::convert::{py_to_mat, py_to_vec};
use crate::errors::to_py_err;
use crate::stack::empty_model;
use crate::tasks::PyTask;
use crate::variables::variable_or_identity;

/// `GenericTask(a, b, variable=None, name=None)`: the constant cost ‖A y − b‖² on `y`
/// (default y = x); the name defaults to `"GenericTask"`.
#[pyclass(name = "GenericTask", module = "wbc.tasks", extends = PyTask, subclass)]
pub struct PyGenericTask;

py_methods! {
    impl PyGenericTask;

    new(args: "(a, b, variable=None, name=None)") {
        let a = py_to_mat(args.get::<Bound<'_, PyAny>>("a")?.as_any(), "A")?;
        let b = py_to_vec(&args.get::<Bound<'_, PyAny>>("b")?, "b")?;
        let n = a.ncols();
        let kernel = GenericTask::new(a, b).map_err(to_py_err)?;
        let variable = variable_or_identity(args.opt("variable")?, n);
        let task = Task::new(args.name()?, Box::new(kernel), variable).map_err(to_py_err)?;
        let base = PyTask::leaf(task, None);
        let model = empty_model()?;
        base.inner
            .update(&model, &mut Data::new(&model))
            .map_err(to_py_err)?;
        Ok(PyClassInitializer::from(base).add_subclass(Self))
    }

    /// Replace `A` and `b` (same sizes).
    #[pyo3(name = "set_A_b")]
    fn set_a_b(slf: PyRef<'_, Self>, a: &Bound<'_, PyAny>, b: &Bound<'_, PyAny>) -> PyResult<()> {
        let (a, b) = (py_to_mat(a, "A")?, py_to_vec(b, "b")?);
        slf.as_super()
            .inner
            .with_leaf(|t| match t.kernel_as::<GenericTask>() {
                Some(k) => k.set_a_b(&a, &b),
                None => Ok(()),
            })
            .and_then(|r| r)
            .map_err(to_py_err)
    }
}

/// Add `GenericTask` to the module.
pub fn register(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add_class::<PyGenericTask>()
}
