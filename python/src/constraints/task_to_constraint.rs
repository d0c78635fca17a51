//! `wbc.constraints.TaskToConstraint`: a task's rows as equalities
//! (`wbc::constraints::task_to_constraint`).

use pyo3::prelude::*;

use wbc::constraints::task_to_constraint::TaskToConstraint;
use wbc::constraints::Constraint;
use wbc::variables::AffineHelper;

use crate::constraints::PyConstraint;
use crate::errors::to_py_err;
use crate::stack::with_robot;
use crate::tasks::PyTask;

/// `TaskToConstraint(task, name=None)`: the task's rows as equalities `A x = b` (OpenSoT's
/// `TaskToConstraint`), e.g. a contact task imposed as hard as the dynamics in one QP.
///
/// The constraint updates the task at each of its updates (the task need not be in a stack)
/// and follows its references, gains and mask; its weight, linear term and local constraints
/// are not carried over. The name defaults to `<task name>_constraint`.
#[pyclass(name = "TaskToConstraint", module = "wbc.constraints", extends = PyConstraint, subclass)]
pub struct PyTaskToConstraint {
    task: Py<PyAny>,
}

#[pymethods]
impl PyTaskToConstraint {
    #[new]
    #[pyo3(signature = (task, name = None))]
    fn new(task: &Bound<'_, PyTask>, name: Option<&str>) -> PyResult<PyClassInitializer<Self>> {
        let py = task.py();
        let (inner, model) = {
            let t = task.borrow();
            (t.inner.clone(), t.model.as_ref().map(|m| m.clone_ref(py)))
        };
        let mut constraint = TaskToConstraint::constraint(&inner).map_err(to_py_err)?;
        if let Some(name) = name {
            let kernel = TaskToConstraint::new(&inner);
            let n = inner.x_size();
            constraint = Constraint::new(name, Box::new(kernel), AffineHelper::identity(n))
                .map_err(to_py_err)?;
        }
        with_robot(py, model.as_ref(), |m, d| constraint.update(m, d))?;
        let base = PyConstraint::leaf(constraint, model);
        Ok(PyClassInitializer::from(base).add_subclass(Self {
            task: task.clone().into_any().unbind(),
        }))
    }

    /// The task whose rows are imposed (the very object given).
    #[getter]
    fn task(&self, py: Python<'_>) -> Py<PyAny> {
        self.task.clone_ref(py)
    }
}

/// Add `TaskToConstraint` to the module.
pub fn register(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add_class::<PyTaskToConstraint>()
}
