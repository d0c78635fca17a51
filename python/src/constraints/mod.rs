//! `wbc.Constraint`, the base class of every constraint (`wbc::constraints`), and the shared
//! construction of the constraint classes: `constraints::generic`,
//! `constraints::task_to_constraint`, `constraints::velocity`, `constraints::acceleration`,
//! `constraints::force`.
//!
//! A constraint class is: its kernel (in the crate), one binding entry (a `#[pyclass]` whose
//! `#[new]` binds its arguments with [`crate::signature::bind`] and calls [`new_constraint`]),
//! and its stub.

pub mod acceleration;
pub mod force;
pub mod generic;
pub mod task_to_constraint;
pub mod velocity;

use numpy::{PyArray1, PyArray2};
use pyo3::prelude::*;

use wbc::constraints::{Constraint, ConstraintKernel, ConstraintRef};
use wbc::model::Data;

use crate::convert::{mat_to_py, vec_to_py};
use crate::errors::{internal_error, to_py_err};
use crate::model::PyModel;
use crate::stack::{common_model, empty_model, qualified_type_name, with_robot};
use crate::variables::{variable_or_identity, PyAffineHelper};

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

    /// Switch the constraint on or off (OpenSoT's `setActive`): an inactive constraint is
    /// dropped from its level (its rows stay, zero with limits ±inf, so the QP keeps its shape
    /// and warm start); switched back on, it recomputes at the next `update()`. On an
    /// aggregate, every part.
    #[pyo3(signature = (active = true))]
    fn set_active(&self, active: bool) {
        self.inner.set_active(active);
    }

    /// Whether the constraint is in force (an aggregate: while any part is).
    fn is_active(&self) -> bool {
        self.inner.is_active()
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

/// A leaf constraint named `name` running `kernel` on `variable` (default: `x` itself, of the
/// kernel's variable size), updated once from `model`.
pub(crate) fn new_constraint(
    model: &Bound<'_, PyModel>,
    name: String,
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

/// A model-free constraint, updated once so that its rows are readable at once.
pub(crate) fn updated_model_free(mut c: Constraint) -> PyResult<PyConstraint> {
    let model = empty_model()?;
    c.update(&model, &mut Data::new(&model))
        .map_err(to_py_err)?;
    Ok(PyConstraint::leaf(c, None))
}

/// The model object of a constraint built on one (an internal error otherwise).
pub(crate) fn model_of<'py>(py: Python<'py>, c: &PyConstraint) -> PyResult<Bound<'py, PyModel>> {
    c.model
        .as_ref()
        .map(|m| m.bind(py).clone())
        .ok_or_else(|| internal_error("constraint without a model"))
}

/// Run `f` on the constraint's kernel of type `K`.
pub(crate) fn constraint_kernel<K: ConstraintKernel, R>(
    c: &PyConstraint,
    f: impl FnOnce(&mut K) -> R,
) -> PyResult<R> {
    c.inner
        .with_leaf(|c| c.kernel_as::<K>().map(f))
        .map_err(to_py_err)?
        .ok_or_else(|| internal_error("the constraint's kernel has another type"))
}

/// Run the fallible `f` on the constraint's kernel of type `K`.
pub(crate) fn try_constraint_kernel<K: ConstraintKernel, R>(
    c: &PyConstraint,
    f: impl FnOnce(&mut K) -> Result<R, wbc::WbcError>,
) -> PyResult<R> {
    constraint_kernel(c, f)?.map_err(to_py_err)
}

/// Add `Constraint`, the generic constraints and the submodules `constraints_velocity`,
/// `constraints_acceleration`, `constraints_force`.
pub fn register(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add_class::<PyConstraint>()?;
    generic::register(m)?;
    task_to_constraint::register(m)?;
    velocity::register(m)?;
    acceleration::register(m)?;
    force::register(m)
}
