//! `wbc.AutoStack`: priority levels and global constraints (`wbc::stack`), and what every
//! stack, task and constraint object shares: the robot it reads.
//!
//! Python objects keep the Python objects they were built from, so that
//! `stack.get_task(name)` returns the very object the user made (a `Cartesian` stays a
//! `Cartesian`, with its `set_reference`).

use pyo3::prelude::*;
use pyo3::types::PyList;

use wbc::model::{Data, Model, ModelOptions};
use wbc::stack::AutoStack;

use crate::constraints::PyConstraint;
use crate::errors::{to_py_err, InvalidArgumentError, UnknownNameError};
use crate::model::PyModel;
use crate::tasks::PyTask;

/// The first model among `models`, checking that all name the same robot object.
pub(crate) fn common_model(
    py: Python<'_>,
    models: &[Option<&Py<PyModel>>],
) -> PyResult<Option<Py<PyModel>>> {
    let mut found: Option<&Py<PyModel>> = None;
    for m in models.iter().flatten() {
        match found {
            Some(f) if !f.is(*m) => {
                return Err(InvalidArgumentError::new_err(
                    "tasks and constraints of one stack must use the same wbc.Model object",
                ))
            }
            _ => found = Some(m),
        }
    }
    Ok(found.map(|m| m.clone_ref(py)))
}

/// Run `f` with the robot of `model`, or with an empty robot for model-free stacks, with the
/// GIL released (`f` is Rust work only: other Python threads run meanwhile).
pub(crate) fn with_robot<R: Send>(
    py: Python<'_>,
    model: Option<&Py<PyModel>>,
    f: impl FnOnce(&Model, &mut Data) -> Result<R, wbc::WbcError> + Send,
) -> PyResult<R> {
    match model {
        Some(m) => {
            let mut guard = m.bind(py).borrow_mut();
            let PyModel { model, data } = &mut *guard;
            py.detach(|| f(model, data)).map_err(to_py_err)
        }
        None => {
            let model = empty_model()?;
            let mut data = Data::new(&model);
            py.detach(|| f(&model, &mut data)).map_err(to_py_err)
        }
    }
}

/// A robot with one link and no joint: what generic, model-free tasks are updated with.
const EMPTY_ROBOT: &str = r#"<robot name="none"><link name="base"><inertial><mass value="1"/><inertia ixx="1" iyy="1" izz="1" ixy="0" ixz="0" iyz="0"/></inertial></link></robot>"#;

pub(crate) fn empty_model() -> PyResult<Model> {
    Model::from_urdf_str(EMPTY_ROBOT, &ModelOptions::default()).map_err(to_py_err)
}

/// `module.Name` of the object's type (e.g. `wbc.tasks.velocity.Cartesian`).
pub(crate) fn qualified_type_name(obj: &Bound<'_, PyAny>) -> PyResult<String> {
    let t = obj.get_type();
    Ok(format!("{}.{}", t.module()?, t.name()?))
}

/// Priority levels and global constraints (OpenSoT's AutoStack).
#[pyclass(name = "AutoStack", module = "wbc")]
pub struct PyAutoStack {
    pub inner: AutoStack,
    pub model: Option<Py<PyModel>>,
    levels: Vec<Py<PyAny>>,
    constraints: Vec<Py<PyAny>>,
}

impl PyAutoStack {
    /// A one-level stack of `task`.
    pub(crate) fn from_task(task: &Bound<'_, PyTask>) -> PyResult<Self> {
        let t = task.borrow();
        Ok(Self {
            inner: AutoStack::new(t.inner.clone()),
            model: t.model.as_ref().map(|m| m.clone_ref(task.py())),
            levels: vec![task.clone().into_any().unbind()],
            constraints: Vec::new(),
        })
    }

    /// Another handle on the same stack.
    pub(crate) fn clone_ref(&self, py: Python<'_>) -> Self {
        Self {
            inner: self.inner.clone(),
            model: self.model.as_ref().map(|m| m.clone_ref(py)),
            levels: self.levels.iter().map(|o| o.clone_ref(py)).collect(),
            constraints: self.constraints.iter().map(|o| o.clone_ref(py)).collect(),
        }
    }

    /// `self / other` for a task or a stack.
    pub(crate) fn hard(mut self, py: Python<'_>, other: &Bound<'_, PyAny>) -> PyResult<Self> {
        let lower = if let Ok(t) = other.cast::<PyTask>() {
            PyAutoStack::from_task(t)?
        } else if let Ok(s) = other.cast::<PyAutoStack>() {
            s.borrow().clone_ref(py)
        } else {
            return Err(InvalidArgumentError::new_err(format!(
                "cannot put a {} under a stack: expected a wbc.Task or wbc.AutoStack",
                other.get_type().name()?
            )));
        };
        self.model = common_model(py, &[self.model.as_ref(), lower.model.as_ref()])?;
        self.inner = self.inner.hard(lower.inner).map_err(to_py_err)?;
        self.levels.extend(lower.levels);
        self.constraints.extend(lower.constraints);
        Ok(self)
    }

    /// Python objects of every task reachable from the levels (for get_task).
    fn task_objects<'py>(&self, py: Python<'py>) -> Vec<Bound<'py, PyTask>> {
        let mut out: Vec<Bound<'py, PyTask>> = Vec::new();
        let mut todo: Vec<Bound<'py, PyAny>> =
            self.levels.iter().map(|o| o.bind(py).clone()).collect();
        while let Some(obj) = todo.pop() {
            if let Ok(t) = obj.cast::<PyTask>() {
                todo.extend(t.borrow().parts.iter().map(|o| o.bind(py).clone()));
                out.push(t.clone());
            }
        }
        out
    }
}

#[pymethods]
impl PyAutoStack {
    /// `AutoStack(task)`: a stack of one level (as OpenSoT's `AutoStack(task)`); further levels
    /// come with `/`, global constraints with `<<`.
    #[new]
    fn new(task: &Bound<'_, PyAny>) -> PyResult<Self> {
        let task = task.cast::<PyTask>().map_err(|_| {
            pyo3::exceptions::PyTypeError::new_err(format!(
                "AutoStack(task): task must be a wbc.Task, got a {}",
                task.get_type()
                    .fully_qualified_name()
                    .map(|n| n.to_string())
                    .unwrap_or_default()
            ))
        })?;
        Self::from_task(task)
    }

    /// `S / T` or `S1 / S2`: a new stack with the lower levels appended.
    fn __truediv__(&self, py: Python<'_>, other: &Bound<'_, PyAny>) -> PyResult<PyAutoStack> {
        self.clone_ref(py).hard(py, other)
    }

    /// `S << C`: a constraint global to every level; returns the stack.
    fn __lshift__<'py>(
        slf: Bound<'py, Self>,
        c: &Bound<'py, PyConstraint>,
    ) -> PyResult<Bound<'py, Self>> {
        {
            let mut s = slf.borrow_mut();
            let mut cb = c.borrow_mut();
            s.model = common_model(slf.py(), &[s.model.as_ref(), cb.model.as_ref()])?;
            s.inner.add_constraint(&cb.inner).map_err(to_py_err)?;
            cb.used = true;
            s.constraints.push(c.clone().into_any().unbind());
        }
        Ok(slf)
    }

    /// Update every task and constraint once from the model.
    pub(crate) fn update(&self, py: Python<'_>) -> PyResult<()> {
        with_robot(py, self.model.as_ref(), |m, d| self.inner.update(m, d))
    }

    /// The task object named `name` (the one you built, with its own methods).
    fn get_task<'py>(&self, py: Python<'py>, name: &str) -> PyResult<Bound<'py, PyTask>> {
        let tasks = self.task_objects(py);
        if let Some(t) = tasks.iter().find(|t| t.borrow().inner.name() == name) {
            return Ok(t.clone());
        }
        self.inner.get_task(name).map_err(to_py_err)?;
        Err(UnknownNameError::new_err(format!("unknown task '{name}'")))
    }

    /// The levels, highest priority first.
    #[getter]
    fn levels<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyList>> {
        PyList::new(py, self.levels.iter().map(|o| o.bind(py)))
    }

    /// The global constraints.
    #[getter]
    fn constraints<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyList>> {
        PyList::new(py, self.constraints.iter().map(|o| o.bind(py)))
    }

    fn __len__(&self) -> usize {
        self.inner.levels().len()
    }
}

/// Add `AutoStack` to the module.
pub fn register(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add_class::<PyAutoStack>()
}
