//! Python classes of the WBC layer: variables, the `Task` and `Constraint` bases with
//! OpenSoT's operators, `AutoStack`, and the `iHQP` / `eHQP` solvers.
//!
//! Python objects keep the Python objects they were built from (`parts`), so that
//! `stack.get_task(name)` returns the very object the user made (a `Cartesian` stays a
//! `Cartesian`, with its `set_reference`).

use nalgebra::DMatrix;
use numpy::{PyArray1, PyArray2};
use pyo3::prelude::*;
use pyo3::types::{PyDict, PyList};

use wbc::constraints::generic::{Bounds, GenericConstraint};
use wbc::constraints::task_to_constraint::TaskToConstraint;
use wbc::constraints::{Constraint, ConstraintRef};
use wbc::model::{Data, Model, ModelOptions};
use wbc::solvers::backend::{create_backend, BackendKind};
use wbc::solvers::ehqp::EHqp;
use wbc::solvers::ihqp::{BackendFactory, IHqp, OnFailure, DEFAULT_EPS_REGULARISATION};
use wbc::stack::{sub_task, sum, AutoStack};
use wbc::tasks::generic::GenericTask;
use wbc::tasks::{Task, TaskRef};
use wbc::variables::{AffineHelper, OptvarHelper};

use crate::convert::{mat_to_py, py_to_mat, py_to_vec, vec_to_py};
use crate::errors::{to_py_err, SolverError, WbcError};
use crate::model::PyModel;

/// `y = M x + p`, an affine map of the QP variable (OpenSoT's AffineHelper).
#[pyclass(name = "AffineHelper", module = "wbc", from_py_object)]
#[derive(Clone)]
pub struct PyAffineHelper {
    pub inner: AffineHelper,
}

#[pymethods]
impl PyAffineHelper {
    /// `AffineHelper(M, p=None)`: `y = M x + p` (`p` defaults to zero).
    #[new]
    #[pyo3(signature = (m, p = None))]
    fn new(m: &Bound<'_, PyAny>, p: Option<&Bound<'_, PyAny>>) -> PyResult<Self> {
        let m = py_to_mat(m, "M")?;
        let p = match p {
            Some(p) => py_to_vec(p, "p")?,
            None => nalgebra::DVector::zeros(m.nrows()),
        };
        Ok(Self {
            inner: AffineHelper::new(m, p).map_err(to_py_err)?,
        })
    }

    /// `y = x` on an `n`-vector `x`.
    #[staticmethod]
    fn identity(n: usize) -> Self {
        Self {
            inner: AffineHelper::identity(n),
        }
    }

    /// The matrix `M`.
    #[getter(M)]
    fn m<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray2<f64>> {
        mat_to_py(py, self.inner.matrix())
    }

    /// The offset `p`.
    #[getter]
    fn p<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        vec_to_py(py, self.inner.offset())
    }

    /// Size of `x`.
    #[getter]
    fn input_size(&self) -> usize {
        self.inner.input_size()
    }

    /// Size of `y`.
    #[getter]
    fn output_size(&self) -> usize {
        self.inner.output_size()
    }

    /// `y = M x + p` at `x`.
    fn get_value<'py>(
        &self,
        py: Python<'py>,
        x: &Bound<'py, PyAny>,
    ) -> PyResult<Bound<'py, PyArray1<f64>>> {
        let x = py_to_vec(x, "x")?;
        Ok(vec_to_py(py, &self.inner.value(&x).map_err(to_py_err)?))
    }

    /// `y1 + y2`, or `y + v` for a constant vector `v`.
    fn __add__(&self, other: &Bound<'_, PyAny>) -> PyResult<Self> {
        let inner = match other.extract::<PyAffineHelper>() {
            Ok(o) => self.inner.try_add(&o.inner),
            Err(_) => self
                .inner
                .add_constant(&py_to_vec(other, "added constant")?),
        };
        Ok(Self {
            inner: inner.map_err(to_py_err)?,
        })
    }

    /// `y1 - y2`, or `y - v`.
    fn __sub__(&self, other: &Bound<'_, PyAny>) -> PyResult<Self> {
        let inner = match other.extract::<PyAffineHelper>() {
            Ok(o) => self.inner.try_sub(&o.inner),
            Err(_) => self
                .inner
                .add_constant(&-py_to_vec(other, "subtracted constant")?),
        };
        Ok(Self {
            inner: inner.map_err(to_py_err)?,
        })
    }

    /// `K * y` (or `K @ y`): the map premultiplied by the matrix `K`.
    fn __rmul__(&self, k: &Bound<'_, PyAny>) -> PyResult<Self> {
        let k = match k.extract::<f64>() {
            Ok(s) => DMatrix::from_diagonal_element(
                self.inner.output_size(),
                self.inner.output_size(),
                s,
            ),
            Err(_) => py_to_mat(k, "K")?,
        };
        Ok(Self {
            inner: self.inner.premultiply(&k).map_err(to_py_err)?,
        })
    }

    fn __rmatmul__(&self, k: &Bound<'_, PyAny>) -> PyResult<Self> {
        self.__rmul__(k)
    }

    /// `y1 / y2`: vertical concatenation (as OpenSoT's AffineHelper).
    fn __truediv__(&self, other: &PyAffineHelper) -> PyResult<Self> {
        self.vstack(other)
    }

    /// Vertical concatenation `[y1; y2]`.
    fn vstack(&self, other: &PyAffineHelper) -> PyResult<Self> {
        Ok(Self {
            inner: self.inner.vstack(&other.inner).map_err(to_py_err)?,
        })
    }
}

/// Named slices of the QP variable (OpenSoT's OptvarHelper).
#[pyclass(name = "OptvarHelper", module = "wbc")]
pub struct PyOptvarHelper {
    inner: OptvarHelper,
}

#[pymethods]
impl PyOptvarHelper {
    /// `OptvarHelper({"qddot": nv, "force": 3, ...})`: variables in the dict's order (a list
    /// of `(name, size)` pairs works too).
    #[new]
    fn new(variables: &Bound<'_, PyAny>) -> PyResult<Self> {
        let variables: Vec<(String, usize)> = match variables.cast::<pyo3::types::PyDict>() {
            Ok(d) => d
                .iter()
                .map(|(k, v)| Ok((k.extract()?, v.extract()?)))
                .collect::<PyResult<_>>()?,
            Err(_) => variables.extract()?,
        };
        Ok(Self {
            inner: OptvarHelper::new(&variables).map_err(to_py_err)?,
        })
    }

    /// The variable `name` as an AffineHelper of x.
    fn get_variable(&self, name: &str) -> PyResult<PyAffineHelper> {
        Ok(PyAffineHelper {
            inner: self.inner.get_variable(name).map_err(to_py_err)?,
        })
    }

    /// Size of x.
    #[getter]
    fn size(&self) -> usize {
        self.inner.size()
    }

    /// Variable names in x order.
    #[getter]
    fn names(&self) -> Vec<String> {
        self.inner.names().to_vec()
    }
}

/// The variable `x` itself when none is given: `y = x` of size `n`.
pub(crate) fn variable_or_identity(variable: Option<PyAffineHelper>, n: usize) -> AffineHelper {
    variable.map_or_else(|| AffineHelper::identity(n), |v| v.inner)
}

/// Base class of every task: `{A, b, W, c}` with OpenSoT's operators.
#[pyclass(name = "Task", module = "wbc", subclass)]
pub struct PyTask {
    pub inner: TaskRef,
    pub model: Option<Py<PyModel>>,
    parts: Vec<Py<PyAny>>,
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

/// The first model among `models`, checking that all name the same robot object.
fn common_model(py: Python<'_>, models: &[Option<&Py<PyModel>>]) -> PyResult<Option<Py<PyModel>>> {
    let mut found: Option<&Py<PyModel>> = None;
    for m in models.iter().flatten() {
        match found {
            Some(f) if !f.is(*m) => {
                return Err(WbcError::new_err(
                    "tasks and constraints of one stack must use the same wbc.Model object",
                ))
            }
            _ => found = Some(m),
        }
    }
    Ok(found.map(|m| m.clone_ref(py)))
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
                return Err(WbcError::new_err(format!(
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

/// `module.Name` of the object's type (e.g. `wbc.tasks.velocity.Cartesian`).
fn qualified_type_name(obj: &Bound<'_, PyAny>) -> PyResult<String> {
    let t = obj.get_type();
    Ok(format!("{}.{}", t.module()?, t.name()?))
}

/// Run `f` with the robot of `model`, or with an empty robot for model-free stacks.
pub(crate) fn with_robot<R>(
    py: Python<'_>,
    model: Option<&Py<PyModel>>,
    f: impl FnOnce(&Model, &mut Data) -> Result<R, wbc::WbcError>,
) -> PyResult<R> {
    match model {
        Some(m) => {
            let mut guard = m.bind(py).borrow_mut();
            let PyModel { model, data } = &mut *guard;
            f(model, data).map_err(to_py_err)
        }
        None => {
            let model = empty_model()?;
            let mut data = Data::new(&model);
            f(&model, &mut data).map_err(to_py_err)
        }
    }
}

/// A robot with one link and no joint: what generic, model-free tasks are updated with.
const EMPTY_ROBOT: &str = r#"<robot name="none"><link name="base"><inertial><mass value="1"/><inertia ixx="1" iyy="1" izz="1" ixy="0" ixz="0" iyz="0"/></inertial></link></robot>"#;

/// `GenericTask(A, b, variable=None)`: the constant cost ‖A y − b‖² on `y` (default y = x).
#[pyclass(name = "GenericTask", module = "wbc.tasks", extends = PyTask)]
pub struct PyGenericTask;

#[pymethods]
impl PyGenericTask {
    #[new]
    #[pyo3(signature = (name, a, b, variable = None))]
    fn new(
        name: &str,
        a: &Bound<'_, PyAny>,
        b: &Bound<'_, PyAny>,
        variable: Option<PyAffineHelper>,
    ) -> PyResult<PyClassInitializer<Self>> {
        let a = py_to_mat(a, "A")?;
        let b = py_to_vec(b, "b")?;
        let n = a.ncols();
        let kernel = GenericTask::new(a, b).map_err(to_py_err)?;
        let task = Task::new(name, Box::new(kernel), variable_or_identity(variable, n))
            .map_err(to_py_err)?;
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

fn empty_model() -> PyResult<Model> {
    Model::from_urdf_str(EMPTY_ROBOT, &ModelOptions::default()).map_err(to_py_err)
}

/// Base class of every constraint: `l <= C x <= u`.
#[pyclass(name = "Constraint", module = "wbc", subclass)]
pub struct PyConstraint {
    pub inner: ConstraintRef,
    pub model: Option<Py<PyModel>>,
    /// Whether a task, a stack or an aggregate holds this constraint (its size is then fixed).
    pub used: bool,
}

impl PyConstraint {
    /// A constraint object for a leaf constraint reading `model` (None for generic ones).
    pub fn leaf(c: Constraint, model: Option<Py<PyModel>>) -> Self {
        Self {
            inner: ConstraintRef::new(c),
            model,
            used: false,
        }
    }
}

#[pymethods]
impl PyConstraint {
    /// The constraint's name.
    #[getter]
    fn name(&self) -> String {
        self.inner.name()
    }

    /// `C` at the last update (0 rows for a bound).
    #[pyo3(name = "get_C")]
    fn get_c_matrix<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyArray2<f64>>> {
        self.inner
            .with_leaf(|c| mat_to_py(py, &c.output().c))
            .map_err(to_py_err)
    }

    /// Lower bounds at the last update.
    fn get_lower_bound<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyArray1<f64>>> {
        self.inner
            .with_leaf(|c| vec_to_py(py, &c.output().l))
            .map_err(to_py_err)
    }

    /// Upper bounds at the last update.
    fn get_upper_bound<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyArray1<f64>>> {
        self.inner
            .with_leaf(|c| vec_to_py(py, &c.output().u))
            .map_err(to_py_err)
    }

    /// Whether this is a bound on a slice of x (handed to the QP as variable bounds).
    fn is_bound(&self) -> PyResult<bool> {
        self.inner
            .with_leaf(|c| c.output().bound_offset.is_some())
            .map_err(to_py_err)
    }

    /// Recompute from the model.
    fn update(&self, py: Python<'_>) -> PyResult<()> {
        with_robot(py, self.model.as_ref(), |m, d| self.inner.update(m, d))
    }

    /// Make the rows relaxable: enforced whenever the level can be solved with them, widened
    /// by the least amount that makes it feasible when it cannot (`iHQP.relaxation` reports
    /// it). Read when a solver is built; on an aggregate, every part. Bounds cannot be relaxed.
    #[pyo3(signature = (relaxable = true))]
    fn set_relaxable(&self, relaxable: bool) -> PyResult<()> {
        self.inner.set_relaxable(relaxable).map_err(to_py_err)
    }

    /// Whether the rows are relaxable (`set_relaxable`).
    fn is_relaxable(&self) -> PyResult<bool> {
        self.inner
            .with_leaf(|c| c.is_relaxable())
            .map_err(to_py_err)
    }

    /// `C1 << C2`: both constraints together.
    fn __lshift__(
        slf: &Bound<'_, Self>,
        other: &Bound<'_, PyConstraint>,
    ) -> PyResult<PyConstraint> {
        let (inner, model) = {
            let (a, b) = (slf.borrow(), other.borrow());
            let model = common_model(slf.py(), &[a.model.as_ref(), b.model.as_ref()])?;
            let inner =
                ConstraintRef::aggregate(&[a.inner.clone(), b.inner.clone()]).map_err(to_py_err)?;
            (inner, model)
        };
        slf.borrow_mut().used = true;
        other.borrow_mut().used = true;
        Ok(PyConstraint {
            inner,
            model,
            used: false,
        })
    }

    fn __repr__(slf: &Bound<'_, Self>) -> PyResult<String> {
        Ok(format!(
            "<{} '{}'>",
            qualified_type_name(slf.as_any())?,
            slf.borrow().inner.name()
        ))
    }
}

/// `GenericConstraint(name, C, l, u, variable=None)`: constant rows `l <= C y <= u`.
#[pyclass(name = "GenericConstraint", module = "wbc.constraints", extends = PyConstraint)]
pub struct PyGenericConstraint;

#[pymethods]
impl PyGenericConstraint {
    #[new]
    #[pyo3(signature = (name, c, l, u, variable = None))]
    fn new(
        name: &str,
        c: &Bound<'_, PyAny>,
        l: &Bound<'_, PyAny>,
        u: &Bound<'_, PyAny>,
        variable: Option<PyAffineHelper>,
    ) -> PyResult<PyClassInitializer<Self>> {
        let c = py_to_mat(c, "C")?;
        let n = c.ncols();
        let kernel =
            GenericConstraint::new(c, py_to_vec(l, "l")?, py_to_vec(u, "u")?).map_err(to_py_err)?;
        let constraint = Constraint::new(name, Box::new(kernel), variable_or_identity(variable, n))
            .map_err(to_py_err)?;
        Ok(PyClassInitializer::from(updated_constraint(constraint)?).add_subclass(Self))
    }
}

/// `Bounds(name, l, u, variable=None)`: `l <= y <= u`.
#[pyclass(name = "Bounds", module = "wbc.constraints", extends = PyConstraint)]
pub struct PyBounds;

#[pymethods]
impl PyBounds {
    #[new]
    #[pyo3(signature = (name, l, u, variable = None))]
    fn new(
        name: &str,
        l: &Bound<'_, PyAny>,
        u: &Bound<'_, PyAny>,
        variable: Option<PyAffineHelper>,
    ) -> PyResult<PyClassInitializer<Self>> {
        let l = py_to_vec(l, "l")?;
        let n = l.len();
        let kernel = Bounds::new(l, py_to_vec(u, "u")?).map_err(to_py_err)?;
        let constraint = Constraint::new(name, Box::new(kernel), variable_or_identity(variable, n))
            .map_err(to_py_err)?;
        Ok(PyClassInitializer::from(updated_constraint(constraint)?).add_subclass(Self))
    }
}

/// `TaskToConstraint(task, name=None)`: the task's rows as equalities `A x = b` (OpenSoT's
/// `TaskToConstraint`), e.g. a contact task imposed as hard as the dynamics in one QP.
///
/// The constraint updates the task at each of its updates (the task need not be in a stack)
/// and follows its references, gains and mask; its weight, linear term and local constraints
/// are not carried over. The name defaults to `<task name>_constraint`.
#[pyclass(name = "TaskToConstraint", module = "wbc.constraints", extends = PyConstraint)]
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

/// A model-free constraint, updated once so that its rows are readable at once.
fn updated_constraint(mut c: Constraint) -> PyResult<PyConstraint> {
    let model = empty_model()?;
    c.update(&model, &mut Data::new(&model))
        .map_err(to_py_err)?;
    Ok(PyConstraint::leaf(c, None))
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
    fn from_task(task: &Bound<'_, PyTask>) -> PyResult<Self> {
        let t = task.borrow();
        Ok(Self {
            inner: AutoStack::new(t.inner.clone()),
            model: t.model.as_ref().map(|m| m.clone_ref(task.py())),
            levels: vec![task.clone().into_any().unbind()],
            constraints: Vec::new(),
        })
    }

    fn clone_ref(&self, py: Python<'_>) -> Self {
        Self {
            inner: self.inner.clone(),
            model: self.model.as_ref().map(|m| m.clone_ref(py)),
            levels: self.levels.iter().map(|o| o.clone_ref(py)).collect(),
            constraints: self.constraints.iter().map(|o| o.clone_ref(py)).collect(),
        }
    }

    /// `self / other` for a task or a stack.
    fn hard(mut self, py: Python<'_>, other: &Bound<'_, PyAny>) -> PyResult<Self> {
        let lower = if let Ok(t) = other.cast::<PyTask>() {
            PyAutoStack::from_task(t)?
        } else if let Ok(s) = other.cast::<PyAutoStack>() {
            s.borrow().clone_ref(py)
        } else {
            return Err(WbcError::new_err(format!(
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
    fn update(&self, py: Python<'_>) -> PyResult<()> {
        with_robot(py, self.model.as_ref(), |m, d| self.inner.update(m, d))
    }

    /// The task object named `name` (the one you built, with its own methods).
    fn get_task<'py>(&self, py: Python<'py>, name: &str) -> PyResult<Bound<'py, PyTask>> {
        let tasks = self.task_objects(py);
        if let Some(t) = tasks.iter().find(|t| t.borrow().inner.name() == name) {
            return Ok(t.clone());
        }
        self.inner.get_task(name).map_err(to_py_err)?;
        Err(WbcError::new_err(format!("unknown task '{name}'")))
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

/// The back-end factory for a back-end name (the error lists the known names).
fn backend_factory(name: &str) -> PyResult<Box<BackendFactory>> {
    let kind = BackendKind::from_name(name).map_err(to_py_err)?;
    Ok(Box::new(move |n, m| create_backend(kind, n, m)))
}

/// The stack of a solver's argument: a stack, or a single task as a one-level stack.
fn as_stack(py: Python<'_>, stack: &Bound<'_, PyAny>) -> PyResult<PyAutoStack> {
    if let Ok(s) = stack.cast::<PyAutoStack>() {
        return Ok(s.borrow().clone_ref(py));
    }
    if let Ok(t) = stack.cast::<PyTask>() {
        return PyAutoStack::from_task(t);
    }
    Err(WbcError::new_err("expected a wbc.AutoStack or a wbc.Task"))
}

/// `iHQP(stack, backend="active_set", eps_regularisation=1e-9, on_failure="degrade",
/// fallback="clarabel")`: one QP per priority level.
#[pyclass(name = "iHQP", module = "wbc", unsendable)]
pub struct PyIHqp {
    inner: IHqp,
    stack: PyAutoStack,
    status: String,
}

#[pymethods]
impl PyIHqp {
    #[new]
    #[pyo3(signature = (stack, backend = "active_set", eps_regularisation = DEFAULT_EPS_REGULARISATION, on_failure = "degrade", fallback = Some("clarabel")))]
    fn new(
        py: Python<'_>,
        stack: &Bound<'_, PyAny>,
        backend: &str,
        eps_regularisation: f64,
        on_failure: &str,
        fallback: Option<&str>,
    ) -> PyResult<Self> {
        let policy = match on_failure {
            "degrade" => OnFailure::Degrade,
            "raise" => OnFailure::Raise,
            other => {
                return Err(WbcError::new_err(format!(
                    "on_failure must be 'degrade' or 'raise', got '{other}'"
                )))
            }
        };
        let stack = as_stack(py, stack)?;
        stack.update(py)?;
        let factory = backend_factory(backend)?;
        let mut inner =
            IHqp::new(stack.inner.clone(), eps_regularisation, &*factory).map_err(to_py_err)?;
        inner.set_on_failure(policy);
        if let Some(name) = fallback.filter(|&f| f != backend) {
            inner.set_fallback(&*backend_factory(name)?);
        }
        Ok(Self {
            inner,
            stack,
            status: "not solved".into(),
        })
    }

    /// Solve at the stack's last update; returns x. Levels are numbered from 0 (the highest
    /// priority). When a level below the first cannot be solved and `on_failure="degrade"`
    /// (the default), returns the solution of the levels above it (every global constraint
    /// holds) and `status` / `degraded_level` say so; level 0 failing, or any level with
    /// `on_failure="raise"`, raises wbc.SolverError (with the level and status), and
    /// `last_solution` then holds the solution of the levels above.
    fn solve<'py>(&mut self, py: Python<'py>) -> PyResult<Bound<'py, PyArray1<f64>>> {
        match self.inner.solve().map(|_| ()) {
            Ok(()) => {
                match self.inner.degraded_level() {
                    None if self.status != "optimal" => self.status = "optimal".into(),
                    None => {}
                    Some(level) => {
                        let failed = self.inner.statuses()[level]
                            .map_or("not solved", crate::qp::status_name);
                        self.status = format!("degraded: level {level} {failed}");
                    }
                }
                Ok(vec_to_py(py, self.inner.last_solution()))
            }
            Err(e) => {
                self.status = e.to_string();
                Err(SolverError::new_err(e.to_string()))
            }
        }
    }

    /// "optimal", "degraded: level <i> <status>" (the solution of the levels above level i
    /// was returned), or the error of the last solve.
    #[getter]
    fn status(&self) -> String {
        self.status.clone()
    }

    /// The QP level `i` was last handed, as a dict of arrays `H, g, A, l, u, lb, ub`
    /// (`wbc.QP(...).solve(**qp)` solves it again): to reproduce or report a failing level.
    fn level_problem<'py>(&self, py: Python<'py>, i: usize) -> PyResult<Bound<'py, PyDict>> {
        let levels = self.inner.statuses().len();
        let p = self.inner.level_problem(i).ok_or_else(|| {
            WbcError::new_err(format!(
                "level {i} does not exist; the stack has {levels} levels"
            ))
        })?;
        let d = PyDict::new(py);
        d.set_item("h", mat_to_py(py, &p.h))?;
        d.set_item("g", vec_to_py(py, &p.g))?;
        d.set_item("a", mat_to_py(py, &p.a))?;
        d.set_item("l", vec_to_py(py, &p.l))?;
        d.set_item("u", vec_to_py(py, &p.u))?;
        d.set_item("lb", vec_to_py(py, &p.lb))?;
        d.set_item("ub", vec_to_py(py, &p.ub))?;
        Ok(d)
    }

    /// Per level: whether the last solve could not solve it with the optimum of the levels
    /// above kept exactly and retried it with that optimum kept to within 1e-6 (relative),
    /// on the back-end, then on the `fallback=` back-end (by default Clarabel behind
    /// `active_set`).
    #[getter]
    fn level_fallback(&self) -> Vec<bool> {
        self.inner.fallbacks()
    }

    /// The level whose failure the last solve degraded past (`on_failure="degrade"`), or None.
    #[getter]
    fn degraded_level(&self) -> Option<usize> {
        self.inner.degraded_level()
    }

    /// "degrade" or "raise": what a failure of a level below the first does.
    #[getter]
    fn on_failure(&self) -> &'static str {
        match self.inner.on_failure() {
            OnFailure::Degrade => "degrade",
            OnFailure::Raise => "raise",
        }
    }

    /// Per level: "optimal", "infeasible", "iteration_limit", "numerical_failure" or None.
    #[getter]
    fn level_status(&self) -> Vec<Option<&'static str>> {
        self.inner
            .statuses()
            .into_iter()
            .map(|s| s.map(crate::qp::status_name))
            .collect()
    }

    /// The solution of the levels the last solve completed.
    #[getter]
    fn last_solution<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        vec_to_py(py, self.inner.last_solution())
    }

    /// Per level, how far the last solve widened the bounds of its relaxable rows
    /// (`Constraint.set_relaxable`; 0.0: not at all).
    #[getter]
    fn relaxation(&self) -> Vec<f64> {
        self.inner.relaxations()
    }

    /// The stack being solved.
    #[getter]
    fn stack(&self, py: Python<'_>) -> PyAutoStack {
        self.stack.clone_ref(py)
    }
}

/// `eHQP(stack, damping=0.0)`: equality-only hierarchy by null-space projections.
#[pyclass(name = "eHQP", module = "wbc")]
pub struct PyEHqp {
    inner: EHqp,
}

#[pymethods]
impl PyEHqp {
    #[new]
    #[pyo3(signature = (stack, damping = 0.0))]
    fn new(py: Python<'_>, stack: &Bound<'_, PyAny>, damping: f64) -> PyResult<Self> {
        let stack = as_stack(py, stack)?;
        Ok(Self {
            inner: EHqp::new(stack.inner.clone(), damping).map_err(to_py_err)?,
        })
    }

    /// Solve at the stack's last update; returns x.
    fn solve<'py>(&mut self, py: Python<'py>) -> PyResult<Bound<'py, PyArray1<f64>>> {
        Ok(vec_to_py(py, self.inner.solve().map_err(to_py_err)?))
    }
}

pub fn register(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add_class::<PyAffineHelper>()?;
    m.add_class::<PyOptvarHelper>()?;
    m.add_class::<PyTask>()?;
    m.add_class::<PyGenericTask>()?;
    m.add_class::<PyConstraint>()?;
    m.add_class::<PyGenericConstraint>()?;
    m.add_class::<PyBounds>()?;
    m.add_class::<PyTaskToConstraint>()?;
    m.add_class::<PyAutoStack>()?;
    m.add_class::<PyIHqp>()?;
    m.add_class::<PyEHqp>()?;
    Ok(())
}
