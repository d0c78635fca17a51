//! `wbc.QP`: one QP back-end of fixed sizes, solved repeatedly from numpy arrays.

use nalgebra::{DMatrix, DMatrixView, DVector};
use numpy::{PyArray1, PyReadonlyArray1, PyReadonlyArray2};
use pyo3::prelude::*;
use wbc::solvers::active_set::ActiveSet;
use wbc::solvers::backend::{BackendKind, QpBackend, QpError, QpProblem, QpStatus};
use wbc::solvers::clarabel_backend::ClarabelBackend;

use crate::errors::to_py_err;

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
        let kind = BackendKind::from_name(backend).map_err(to_py_err)?;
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
        let sol = self.backend.get().solve(&self.problem).map_err(to_py_err)?;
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

/// Add `QP` to the module.
pub fn register(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add_class::<Qp>()
}
