//! `wbc.AffineHelper` and `wbc.OptvarHelper`: the variables of the QP (`wbc::variables`).

use nalgebra::DMatrix;
use numpy::{PyArray1, PyArray2};
use pyo3::prelude::*;

use wbc::variables::{AffineHelper, OptvarHelper};

use crate::convert::{mat_to_py, py_to_mat, py_to_vec, vec_to_py};
use crate::errors::to_py_err;

/// `y = M x + p`, an affine map of the QP variable (OpenSoT's AffineHelper).
#[pyclass(name = "AffineHelper", module = "wbc", from_py_object, subclass)]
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
#[pyclass(name = "OptvarHelper", module = "wbc", subclass)]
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

/// Add the variable classes to the module.
pub fn register(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add_class::<PyAffineHelper>()?;
    m.add_class::<PyOptvarHelper>()
}
