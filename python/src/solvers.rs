//! `wbc.QP` (one back-end on its own), `wbc.iHQP` and `wbc.eHQP` (`wbc::solvers`).

use nalgebra::{DMatrix, DMatrixView, DVector};
use numpy::{PyArray1, PyReadonlyArray1, PyReadonlyArray2};
use pyo3::prelude::*;
use pyo3::types::PyDict;
use wbc::solvers::active_set::ActiveSet;
use wbc::solvers::backend::{create_backend, BackendKind, QpBackend, QpError, QpProblem, QpStatus};
use wbc::solvers::clarabel_backend::ClarabelBackend;
use wbc::solvers::ehqp::EHqp;
use wbc::solvers::ihqp::{BackendFactory, IHqp, OnFailure, Retry, DEFAULT_EPS_REGULARISATION};

use crate::convert::{mat_to_py, vec_to_py};
use crate::errors::{
    solver_error, to_py_err, InvalidArgumentError, InvalidParameterError, UnknownNameError,
};
use crate::stack::{with_robot, PyAutoStack};
use crate::tasks::PyTask;

/// The concrete back-ends (an enum rather than a trait object keeps the class `Send + Sync`).
enum Backend {
    ActiveSet(Box<ActiveSet>),
    Clarabel(Box<ClarabelBackend>),
}

impl Backend {
    fn get(&mut self) -> &mut dyn QpBackend {
        match self {
            Backend::ActiveSet(b) => b.as_mut(),
            Backend::Clarabel(b) => b.as_mut(),
        }
    }
}

/// A QP solver for problems of `n` variables and `m` general rows:
///
///     minimise ½ xᵀHx + gᵀx  subject to  l ≤ A x ≤ u,  lb ≤ x ≤ ub
///
/// Rows with `l == u` are equalities; `±inf` marks a missing side. `backend` is
/// `"active_set"` (default: dense dual active set, warm-started from the previous solve) or
/// `"clarabel"` (interior point). Multipliers follow `H x + g + Aᵀy + z = 0`: `y[i] > 0` when
/// row `i` is at its upper limit, `< 0` at its lower limit; `z` likewise for the bounds.
#[pyclass(module = "wbc._wbc", name = "QP")]
pub struct Qp {
    n: usize,
    m: usize,
    backend: Backend,
    name: &'static str,
    problem: QpProblem,
    status: QpStatus,
    iterations: usize,
    y: DVector<f64>,
    z: DVector<f64>,
}

/// The Python name of a QP status.
pub fn status_name(s: QpStatus) -> &'static str {
    match s {
        QpStatus::Optimal => "optimal",
        QpStatus::Infeasible => "infeasible",
        QpStatus::IterationLimit => "iteration_limit",
        QpStatus::NumericalFailure => "numerical_failure",
    }
}

fn dim_err(name: &'static str, got: String, expected: String) -> PyErr {
    to_py_err(QpError::Dimension {
        name,
        got,
        expected,
    })
}

/// Copy a 2-D array into a column-major matrix of the expected shape. With `symmetric_part`
/// the caller only needs `dst + dstᵀ` (a Hessian), so a C-ordered array is copied as it lies
/// in memory — its transpose, with the same symmetric part.
fn copy_matrix(
    name: &'static str,
    src: &PyReadonlyArray2<'_, f64>,
    dst: &mut DMatrix<f64>,
    symmetric_part: bool,
) -> PyResult<()> {
    let view = src.as_array();
    let (r, c) = view.dim();
    if (r, c) != dst.shape() {
        return Err(dim_err(
            name,
            format!("{r}x{c}"),
            format!("{}x{}", dst.nrows(), dst.ncols()),
        ));
    }
    if let Some(s) = view.as_slice() {
        if symmetric_part {
            dst.as_mut_slice().copy_from_slice(s);
        } else {
            // C order: a row-major view of the same memory, copied by nalgebra.
            dst.copy_from(&DMatrixView::from_slice_with_strides(s, r, c, c, 1));
        }
    } else {
        for ((i, j), &v) in view.indexed_iter() {
            dst[(i, j)] = v;
        }
    }
    Ok(())
}

/// Copy a 1-D array (or fill with `default` when absent) into a vector of the expected length.
fn copy_vector(
    name: &'static str,
    src: Option<&PyReadonlyArray1<'_, f64>>,
    dst: &mut DVector<f64>,
    default: f64,
) -> PyResult<()> {
    let Some(src) = src else {
        dst.fill(default);
        return Ok(());
    };
    let view = src.as_array();
    if view.len() != dst.len() {
        return Err(dim_err(
            name,
            format!("{}", view.len()),
            format!("{}", dst.len()),
        ));
    }
    match view.as_slice() {
        Some(s) => dst.as_mut_slice().copy_from_slice(s),
        None => {
            for (d, &v) in dst.iter_mut().zip(view.iter()) {
                *d = v;
            }
        }
    }
    Ok(())
}

#[pymethods]
impl Qp {
    /// Set up a solver for `n` variables and `m` rows; unknown `backend` names raise
    /// `WbcError` listing the known ones.
    #[new]
    #[pyo3(signature = (n, m, backend = "active_set"))]
    fn new(n: usize, m: usize, backend: &str) -> PyResult<Self> {
        let kind = backend_kind(backend)?;
        let b = match kind {
            BackendKind::ActiveSet => Backend::ActiveSet(Box::new(ActiveSet::new(n, m))),
            BackendKind::Clarabel => Backend::Clarabel(Box::new(ClarabelBackend::new(n, m))),
        };
        Ok(Self {
            n,
            m,
            backend: b,
            name: kind.name(),
            problem: QpProblem::new(n, m),
            status: QpStatus::NumericalFailure,
            iterations: 0,
            y: DVector::zeros(m),
            z: DVector::zeros(n),
        })
    }

    /// Solve and return `x` (float64 arrays; `A` has shape `(m, n)`). `A`, `l`, `u`, `lb`,
    /// `ub` may be omitted (no rows / no limits). Check `.status` before using `x`: it is a
    /// solution only when the status is `"optimal"`. Bad input (NaN, inf in `H`, `g` or `A`,
    /// wrong sizes, `l > u`) raises `WbcError`.
    #[pyo3(signature = (h, g, a = None, l = None, u = None, lb = None, ub = None))]
    #[allow(clippy::too_many_arguments)]
    fn solve<'py>(
        &mut self,
        py: Python<'py>,
        h: PyReadonlyArray2<'py, f64>,
        g: PyReadonlyArray1<'py, f64>,
        a: Option<PyReadonlyArray2<'py, f64>>,
        l: Option<PyReadonlyArray1<'py, f64>>,
        u: Option<PyReadonlyArray1<'py, f64>>,
        lb: Option<PyReadonlyArray1<'py, f64>>,
        ub: Option<PyReadonlyArray1<'py, f64>>,
    ) -> PyResult<Bound<'py, PyArray1<f64>>> {
        let p = &mut self.problem;
        copy_matrix("H", &h, &mut p.h, true)?;
        copy_vector("g", Some(&g), &mut p.g, 0.0)?;
        match &a {
            Some(a) => copy_matrix("A", a, &mut p.a, false)?,
            None if self.m == 0 => {}
            None => {
                return Err(dim_err(
                    "A",
                    "None".into(),
                    format!("{}x{}", self.m, self.n),
                ))
            }
        }
        copy_vector("l", l.as_ref(), &mut p.l, f64::NEG_INFINITY)?;
        copy_vector("u", u.as_ref(), &mut p.u, f64::INFINITY)?;
        copy_vector("lb", lb.as_ref(), &mut p.lb, f64::NEG_INFINITY)?;
        copy_vector("ub", ub.as_ref(), &mut p.ub, f64::INFINITY)?;
        let (backend, problem) = (&mut self.backend, &self.problem);
        let sol = py
            .detach(|| backend.get().solve(problem))
            .map_err(to_py_err)?;
        self.status = sol.status;
        self.iterations = sol.iterations;
        self.y.copy_from(&sol.y);
        self.z.copy_from(&sol.z);
        Ok(PyArray1::from_slice(py, sol.x.as_slice()))
    }

    /// Status of the last solve: `"optimal"`, `"infeasible"`, `"iteration_limit"` or
    /// `"numerical_failure"` (also before the first solve).
    #[getter]
    fn status(&self) -> &'static str {
        status_name(self.status)
    }

    /// Iterations of the last solve (active-set changes, or interior-point iterations).
    #[getter]
    fn iterations(&self) -> usize {
        self.iterations
    }

    /// Multipliers of the rows (length `m`) from the last solve.
    #[getter]
    fn y<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        PyArray1::from_slice(py, self.y.as_slice())
    }

    /// Multipliers of the variable bounds (length `n`) from the last solve.
    #[getter]
    fn z<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        PyArray1::from_slice(py, self.z.as_slice())
    }

    /// Name of the back-end.
    #[getter]
    fn backend(&self) -> &'static str {
        self.name
    }

    /// Number of variables.
    #[getter]
    fn n(&self) -> usize {
        self.n
    }

    /// Number of general rows.
    #[getter]
    fn m(&self) -> usize {
        self.m
    }

    /// Forget the warm start: the next solve starts cold.
    fn reset(&mut self) {
        self.backend.get().reset();
    }

    fn __repr__(&self) -> String {
        format!("QP(n={}, m={}, backend={:?})", self.n, self.m, self.name)
    }
}

/// The back-end of a name (`UnknownNameError` listing the known names otherwise).
fn backend_kind(name: &str) -> PyResult<BackendKind> {
    BackendKind::from_name(name).map_err(|e| UnknownNameError::new_err(e.to_string()))
}

/// The back-end factory for a back-end name.
fn backend_factory(name: &str) -> PyResult<Box<BackendFactory>> {
    let kind = backend_kind(name)?;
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
    Err(InvalidArgumentError::new_err(format!(
        "expected a wbc.AutoStack or a wbc.Task, got a {}",
        stack.get_type().fully_qualified_name()?
    )))
}

/// `iHQP(stack, backend="active_set", eps_regularisation=1e-9, on_failure="degrade",
/// fallback="clarabel")`: one QP per priority level.
#[pyclass(name = "iHQP", module = "wbc")]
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
                return Err(InvalidParameterError::new_err(format!(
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
    ///
    /// `update=True` first updates the stack from its model, as `stack.update()` does: one call
    /// and one release of the GIL for both (a threaded vector env hands the GIL over less).
    #[pyo3(signature = (update = false))]
    fn solve<'py>(&mut self, py: Python<'py>, update: bool) -> PyResult<Bound<'py, PyArray1<f64>>> {
        let inner = &mut self.inner;
        let outcome = if update {
            with_robot(py, self.stack.model.as_ref(), |model, data| {
                inner.stack().update(model, data)?;
                Ok(inner.solve().map(|_| ()))
            })?
        } else {
            py.detach(|| inner.solve().map(|_| ()))
        };
        self.record(py, outcome)?;
        Ok(vec_to_py(py, self.inner.last_solution()))
    }

    /// "optimal", "degraded: level <i> <status>" (the solution of the levels above level i
    /// was returned), or the error of the last solve.
    #[getter]
    fn status(&self) -> String {
        self.status.clone()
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

    /// Per level: whether the back-end failed the level in the last solve, so that it was
    /// retried (``level_retry`` says how).
    #[getter]
    fn level_fallback(&self) -> Vec<bool> {
        self.inner.fallbacks()
    }

    /// Per level, the last retry of the last solve, whose outcome is the level's status:
    /// ``None`` (solved at once), ``"eliminated"`` (its equalities eliminated, exact),
    /// ``"banded"`` (the optimum of the levels above kept to within 1e-6, relative) or
    /// ``"fallback"`` (the banded QP on the ``fallback=`` back-end).
    #[getter]
    fn level_retry(&self) -> Vec<Option<&'static str>> {
        self.inner
            .retries()
            .into_iter()
            .map(|r| r.map(Retry::name))
            .collect()
    }

    /// The QP level `i` was last handed, as a dict of arrays `h, g, a, l, u, lb, ub`
    /// (`wbc.QP(n, m).solve(**qp)` solves it again): to reproduce or report a failing level.
    fn level_problem<'py>(&self, py: Python<'py>, i: usize) -> PyResult<Bound<'py, PyDict>> {
        let levels = self.inner.statuses().len();
        let p = self.inner.level_problem(i).ok_or_else(|| {
            InvalidArgumentError::new_err(format!(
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

    /// Per level: "optimal", "infeasible", "iteration_limit", "numerical_failure" or None.
    #[getter]
    fn level_status(&self) -> Vec<Option<&'static str>> {
        self.inner
            .statuses()
            .into_iter()
            .map(|s| s.map(status_name))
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

impl PyIHqp {
    /// The solver (for `wbc.solve_all`).
    pub(crate) fn inner_mut(&mut self) -> &mut IHqp {
        &mut self.inner
    }

    /// The robot its stack reads (`None`: a model-free stack).
    pub(crate) fn model(&self) -> Option<&Py<crate::model::PyModel>> {
        self.stack.model.as_ref()
    }

    /// Keep the `status` of a solve's outcome; a failure becomes its Python exception.
    pub(crate) fn record(
        &mut self,
        py: Python<'_>,
        outcome: Result<(), wbc::WbcError>,
    ) -> PyResult<()> {
        match outcome {
            Ok(()) => {
                match self.inner.degraded_level() {
                    None if self.status != "optimal" => self.status = "optimal".into(),
                    None => {}
                    Some(level) => {
                        let failed = self.inner.statuses()[level].map_or("not solved", status_name);
                        self.status = format!("degraded: level {level} {failed}");
                    }
                }
                Ok(())
            }
            Err(e) => {
                self.status = e.to_string();
                Err(self.failure(py, e))
            }
        }
    }

    /// The exception of a failed solve: the `SolverError` subclass of the failed level's
    /// status, or the error's own class for bad input.
    fn failure(&self, py: Python<'_>, e: wbc::WbcError) -> PyErr {
        let failed = self
            .inner
            .statuses()
            .into_iter()
            .enumerate()
            .find_map(|(level, s)| s.filter(|s| *s != QpStatus::Optimal).map(|s| (level, s)));
        match (&e, failed) {
            (wbc::WbcError::SolverFailed { .. }, Some((level, status))) => {
                solver_error(py, e.to_string(), level, status)
            }
            _ => to_py_err(e),
        }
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
        let inner = &mut self.inner;
        let x = py.detach(|| inner.solve()).map_err(to_py_err)?;
        Ok(vec_to_py(py, x))
    }
}

/// Add `QP`, `iHQP` and `eHQP` to the module.
pub fn register(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add_class::<Qp>()?;
    m.add_class::<PyIHqp>()?;
    m.add_class::<PyEHqp>()
}
