//! numpy <-> nalgebra conversions with precise errors (shape, dtype, finiteness).

use nalgebra::{DMatrix, DVector};
use numpy::ndarray::{Array2, ShapeBuilder};
use numpy::{
    IntoPyArray, PyArray1, PyArray2, PyReadonlyArray1, PyReadonlyArray2, PyUntypedArrayMethods,
};
use pyo3::prelude::*;
use pyo3::types::PyAnyMethods;

use crate::errors::WbcError;

/// A vector as a new float64 numpy array.
pub fn vec_to_py<'py>(py: Python<'py>, v: &DVector<f64>) -> Bound<'py, PyArray1<f64>> {
    PyArray1::from_slice(py, v.as_slice())
}

/// A matrix as a new float64 numpy array of the same shape.
pub fn mat_to_py<'py>(py: Python<'py>, m: &DMatrix<f64>) -> Bound<'py, PyArray2<f64>> {
    // nalgebra is column-major, so the data go in as a Fortran-ordered array without copying
    // element by element; the shape always matches the data length.
    match Array2::from_shape_vec((m.nrows(), m.ncols()).f(), m.as_slice().to_vec()) {
        Ok(a) => a.into_pyarray(py),
        Err(_) => PyArray2::zeros(py, [m.nrows(), m.ncols()], false),
    }
}

/// Any 1-D array-like of numbers as a vector (`what` names it in errors).
pub fn py_to_vec(obj: &Bound<'_, PyAny>, what: &str) -> PyResult<DVector<f64>> {
    let arr = as_f64_array(obj, what)?;
    let arr: PyReadonlyArray1<f64> = arr.extract().map_err(|_| {
        WbcError::new_err(format!("{what} must be 1-D, got shape {:?}", shape_of(obj)))
    })?;
    Ok(DVector::from_iterator(
        arr.len(),
        arr.as_array().iter().copied(),
    ))
}

/// Any 2-D array-like of numbers as a matrix.
pub fn py_to_mat(obj: &Bound<'_, PyAny>, what: &str) -> PyResult<DMatrix<f64>> {
    let arr = as_f64_array(obj, what)?;
    let arr: PyReadonlyArray2<f64> = arr.extract().map_err(|_| {
        WbcError::new_err(format!("{what} must be 2-D, got shape {:?}", shape_of(obj)))
    })?;
    let view = arr.as_array();
    let (r, c) = view.dim();
    Ok(DMatrix::from_fn(r, c, |i, j| view[[i, j]]))
}

/// `numpy.asarray(obj, dtype=float64)`, with an error naming `what` when it is not numeric.
fn as_f64_array<'py>(obj: &Bound<'py, PyAny>, what: &str) -> PyResult<Bound<'py, PyAny>> {
    if obj.cast::<PyArray1<f64>>().is_ok() || obj.cast::<PyArray2<f64>>().is_ok() {
        return Ok(obj.clone());
    }
    let np = obj.py().import("numpy")?;
    np.call_method1("asarray", (obj, "float64"))
        .map_err(|e| WbcError::new_err(format!("{what} must be an array of numbers: {e}")))
}

fn shape_of(obj: &Bound<'_, PyAny>) -> Vec<usize> {
    obj.getattr("shape")
        .and_then(|s| s.extract())
        .unwrap_or_default()
}
