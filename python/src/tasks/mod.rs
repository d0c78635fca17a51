//! `wbc.Task`, the base class of every task with OpenSoT's operators (`wbc::tasks`), and the
//! shared construction of the task classes: `tasks::generic`, `tasks::velocity`,
//! `tasks::acceleration`.
//!
//! A task class is: its kernel (in the crate), one binding entry (a `#[pyclass]` whose `#[new]`
//! binds its arguments with [`crate::signature::bind`] and calls [`new_task`]), and its stub.

/// [`py_methods!`] of the two levels' `Cartesian` classes (structs with the fields `distal`
/// and `base`), with the methods they share: `get_reference`, `get_actual_pose`, `get_error`
/// of the kernel and the `distal_link`, `base_link` getters. The class states the rest in the
/// `py_methods!` form, its `kernel … in PyTask { … }` block included.
macro_rules! cartesian_py_methods {
    (
        impl $class:ident;

        new $new:tt $body:block

        kernel $kernel:ident in $holder:ident { $($items:tt)* }
        $($methods:tt)*
    ) => {
        py_methods! {
            impl $class;

            new $new $body

            kernel $kernel in $holder {
                /// The reference pose `(position[3], rotation[3, 3])`.
                fn get_reference() => reference;
                /// The pose of the distal link in the base link at the last update.
                fn get_actual_pose() => actual_pose;
                /// `[p_ref − p; orientation error]` (6) at the last update.
                fn get_error() => error;
                $($items)*
            }

            /// The distal link's name.
            #[getter]
            fn distal_link(&self) -> String {
                self.distal.clone()
            }

            /// The base link's name (`"world"` for the world).
            #[getter]
            fn base_link(&self) -> String {
                self.base.clone()
            }

            $($methods)*
        }
    };
}

pub mod acceleration;
pub mod generic;
pub mod velocity;

use numpy::{PyArray1, PyArray2};
use pyo3::prelude::*;

use wbc::model::{Data, Model};
use wbc::stack::{sub_task, sum};
use wbc::tasks::velocity::cartesian::WORLD;
use wbc::tasks::{Task, TaskKernel, TaskRef};

use crate::constraints::PyConstraint;
use crate::convert::{mat_to_py, py_to_mat, vec_to_py};
use crate::errors::{internal_error, to_py_err, DimensionError};
use crate::model::PyModel;
use crate::signature::Args;
use crate::stack::{common_model, qualified_type_name, with_robot, PyAutoStack};
use crate::variables::{variable_or_identity, PyAffineHelper};

/// Base class of every task: `{A, b, W, c}` with OpenSoT's operators.
#[pyclass(name = "Task", module = "wbc", subclass)]
pub struct PyTask {
    pub inner: TaskRef,
    pub model: Option<Py<PyModel>>,
    /// The Python objects this task was built from (for `AutoStack.get_task`).
    pub parts: Vec<Py<PyAny>>,
}

impl PyTask {
    /// A task object for a leaf task; `model` is the robot it reads (None for generic tasks).
    pub fn leaf(task: Task, model: Option<Py<PyModel>>) -> Self {
        Self {
            inner: TaskRef::new(task),
            model,
            parts: Vec::new(),
        }
    }

    fn composite(inner: TaskRef, parts: Vec<Py<PyAny>>, model: Option<Py<PyModel>>) -> Self {
        Self {
            inner,
            model,
            parts,
        }
    }
}

#[pymethods]
impl PyTask {
    /// The task's name.
    #[getter]
    fn name(&self) -> String {
        self.inner.name()
    }

    /// `A` (rows x size of x) at the last update.
    #[pyo3(name = "get_A")]
    fn get_a<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray2<f64>> {
        self.inner.with_output(|o| mat_to_py(py, &o.a))
    }

    /// `b` at the last update.
    fn get_b<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        self.inner.with_output(|o| vec_to_py(py, &o.b))
    }

    /// The linear term `c`.
    fn get_c<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        self.inner.with_output(|o| vec_to_py(py, &o.c))
    }

    /// The weight `W`.
    fn get_weight<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray2<f64>> {
        self.inner.with_output(|o| mat_to_py(py, &o.w))
    }

    /// Set the weight: a scalar `w > 0` (W = w I) or a symmetric positive-definite matrix.
    fn set_weight(&self, w: &Bound<'_, PyAny>) -> PyResult<()> {
        match w.extract::<f64>() {
            Ok(s) => self.inner.set_scalar_weight(s),
            Err(_) => self.inner.set_weight(&py_to_mat(w, "weight")?),
        }
        .map_err(to_py_err)
    }

    /// The gain lambda.
    fn get_lambda(&self) -> PyResult<f64> {
        self.inner.with_leaf(|t| t.lambda()).map_err(to_py_err)
    }

    /// Set the gain lambda (finite, >= 0).
    fn set_lambda(&self, value: f64) -> PyResult<()> {
        self.inner
            .with_leaf(|t| t.set_lambda(value))
            .and_then(|r| r)
            .map_err(to_py_err)
    }

    /// Restrict the task to the joints marked True.
    fn set_active_joints_mask(&self, mask: Vec<bool>) -> PyResult<()> {
        self.inner
            .with_leaf(|t| t.set_active_joints_mask(&mask))
            .and_then(|r| r)
            .map_err(to_py_err)
    }

    /// The active-joint mask.
    fn get_active_joints_mask(&self) -> PyResult<Vec<bool>> {
        self.inner
            .with_leaf(|t| t.active_joints_mask())
            .map_err(to_py_err)
    }

    /// Switch the task on or off (OpenSoT's `setActive`): an inactive task contributes nothing
    /// (its rows stay, zero, so the QP keeps its shape and warm start); weight, gains and
    /// references are kept; switched back on, it recomputes at the next `update()`. On a sum,
    /// every part; on a subtask, the task it selects rows of.
    #[pyo3(signature = (active = true))]
    fn set_active(&self, active: bool) {
        self.inner.set_active(active);
    }

    /// Whether the task contributes (a composite: while any part does).
    fn is_active(&self) -> bool {
        self.inner.is_active()
    }

    /// Recompute `A`, `b` from the model (a stack's `update()` does it for all its tasks).
    fn update(&self, py: Python<'_>) -> PyResult<()> {
        with_robot(py, self.model.as_ref(), |m, d| self.inner.update(m, d))
    }

    /// `T1 + T2`: soft priority.
    fn __add__(slf: &Bound<'_, Self>, other: &Bound<'_, PyTask>) -> PyResult<PyTask> {
        let py = slf.py();
        let (a, b) = (slf.borrow(), other.borrow());
        let model = common_model(py, &[a.model.as_ref(), b.model.as_ref()])?;
        let inner = sum(&[a.inner.clone(), b.inner.clone()]).map_err(to_py_err)?;
        let parts = vec![
            slf.clone().into_any().unbind(),
            other.clone().into_any().unbind(),
        ];
        Ok(PyTask::composite(inner, parts, model))
    }

    /// `a * T` (scales the weight by `a > 0`) or `E * T` (sets the weight to `E`); returns `T`.
    fn __rmul__<'py>(slf: Bound<'py, Self>, w: &Bound<'py, PyAny>) -> PyResult<Bound<'py, Self>> {
        {
            let t = slf.borrow();
            match w.extract::<f64>() {
                Ok(a) => t.inner.scale_weight(a),
                Err(_) => t.inner.set_weight(&py_to_mat(w, "weight")?),
            }
            .map_err(to_py_err)?;
        }
        Ok(slf)
    }

    fn __mul__<'py>(slf: Bound<'py, Self>, w: &Bound<'py, PyAny>) -> PyResult<Bound<'py, Self>> {
        Self::__rmul__(slf, w)
    }

    /// `T % [rows]`: a sub-task of the given rows.
    fn __mod__(slf: &Bound<'_, Self>, rows: Vec<usize>) -> PyResult<PyTask> {
        let t = slf.borrow();
        let inner = sub_task(&t.inner, &rows).map_err(to_py_err)?;
        let model = t.model.as_ref().map(|m| m.clone_ref(slf.py()));
        Ok(PyTask::composite(
            inner,
            vec![slf.clone().into_any().unbind()],
            model,
        ))
    }

    /// `T1 / T2` or `T / S`: hard priority, a stack of levels.
    fn __truediv__(slf: &Bound<'_, Self>, other: &Bound<'_, PyAny>) -> PyResult<PyAutoStack> {
        let upper = PyAutoStack::from_task(slf)?;
        upper.hard(slf.py(), other)
    }

    /// `T << C`: a constraint local to this task; returns `T`.
    fn __lshift__<'py>(
        slf: Bound<'py, Self>,
        c: &Bound<'py, PyConstraint>,
    ) -> PyResult<Bound<'py, Self>> {
        {
            let mut t = slf.borrow_mut();
            let mut cb = c.borrow_mut();
            t.model = common_model(slf.py(), &[t.model.as_ref(), cb.model.as_ref()])?;
            if cb.inner.x_size() != t.inner.x_size() {
                return Err(DimensionError::new_err(format!(
                    "constraint '{}' acts on an x of size {}, task '{}' on {}",
                    cb.inner.name(),
                    cb.inner.x_size(),
                    t.inner.name(),
                    t.inner.x_size()
                )));
            }
            t.inner.add_constraint(&cb.inner);
            cb.used = true;
            t.parts.push(c.clone().into_any().unbind());
        }
        Ok(slf)
    }

    fn __repr__(slf: &Bound<'_, Self>) -> PyResult<String> {
        let t = slf.borrow();
        Ok(format!(
            "<{} '{}' rows={}>",
            qualified_type_name(slf.as_any())?,
            t.inner.name(),
            t.inner.rows()
        ))
    }
}

/// A leaf task named `name` running `kernel` on `variable` (default: `x` itself, of the
/// kernel's variable size), updated once from `model` so that its rows are readable at once.
pub(crate) fn new_task(
    model: &Bound<'_, PyModel>,
    name: String,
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

/// The leaf task of a `(model, variable=None, name=None)` constructor call: the kernel
/// `make(model, data)` on the call's variable, named by the call or after the class.
pub(crate) fn model_task<K: TaskKernel>(
    args: &Args<'_>,
    make: impl FnOnce(&Model, &Data) -> Result<K, wbc::WbcError>,
) -> PyResult<PyTask> {
    let model = args.model()?;
    let kernel = {
        let m = model.borrow();
        make(&m.model, &m.data).map_err(to_py_err)?
    };
    new_task(&model, args.name()?, kernel, args.opt("variable")?)
}

/// The leaf task of a `Cartesian` constructor call (both levels) with its distal and base
/// links: the kernel `make(model, data, distal, base)` on the call's variable, named
/// `"Cartesian_<distal_link>"` unless the call names it.
pub(crate) fn cartesian_task<K: TaskKernel>(
    args: &Args<'_>,
    make: impl FnOnce(&Model, &Data, &str, &str) -> Result<K, wbc::WbcError>,
) -> PyResult<(PyTask, String, String)> {
    let model = args.model()?;
    let distal: String = args.get("distal_link")?;
    let base: String = args.or("base_link", WORLD.to_string())?;
    let kernel = {
        let m = model.borrow();
        make(&m.model, &m.data, &distal, &base).map_err(to_py_err)?
    };
    let name = args.name_or(|| format!("Cartesian_{distal}"))?;
    let task = new_task(&model, name, kernel, args.opt("variable")?)?;
    Ok((task, distal, base))
}

/// Run `f` on the task's kernel of type `K`.
pub(crate) fn task_kernel<K: TaskKernel, R>(
    task: &PyTask,
    f: impl FnOnce(&mut K) -> R,
) -> PyResult<R> {
    task.inner
        .with_leaf(|t| t.kernel_as::<K>().map(f))
        .map_err(to_py_err)?
        .ok_or_else(|| internal_error("the task's kernel has another type"))
}

/// Run the fallible `f` on the task's kernel of type `K`.
pub(crate) fn try_task_kernel<K: TaskKernel, R>(
    task: &PyTask,
    f: impl FnOnce(&mut K) -> Result<R, wbc::WbcError>,
) -> PyResult<R> {
    task_kernel(task, f)?.map_err(to_py_err)
}

/// Add `Task`, `GenericTask` and the submodules `tasks_velocity`, `tasks_acceleration`.
pub fn register(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add_class::<PyTask>()?;
    generic::register(m)?;
    velocity::register(m)?;
    acceleration::register(m)
}
