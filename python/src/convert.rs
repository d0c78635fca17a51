//! The one converter module of the bindings: numpy <-> nalgebra (and plain buffers) with
//! precise errors naming the argument (shape: `DimensionError`, NaN/inf: `NotFiniteError`,
//! anything else: `InvalidArgumentError`).

use nalgebra::{
    DMatrix, DVector, Dyn, Isometry3, Matrix3, MatrixViewMut, Rotation3, SVector, Translation3,
    UnitQuaternion, Vector3,
};
use numpy::ndarray::{Array2, ArrayView2, ShapeBuilder};
use numpy::{
    IntoPyArray, PyArray1, PyArray2, PyArrayMethods, PyReadonlyArray1, PyReadonlyArray2,
    PyUntypedArrayMethods,
};
use pyo3::prelude::*;
use pyo3::types::PyAnyMethods;

use crate::errors::{DimensionError, InvalidArgumentError, NotFiniteError};

/// A row-major (C-order) view of a buffer, as an nalgebra matrix.
pub type RowMajorView<'a> = MatrixViewMut<'a, f64, Dyn, Dyn, Dyn, Dyn>;

/// A new C-order `rows x cols` array filled by `fill` (a row-major view of its buffer).
pub fn filled_matrix<'py>(
    py: Python<'py>,
    rows: usize,
    cols: usize,
    fill: impl FnOnce(&mut RowMajorView<'_>),
) -> PyResult<Bound<'py, PyArray2<f64>>> {
    let mut buffer = vec![0.0; rows * cols];
    fill(&mut RowMajorView::from_slice_with_strides_mut(
        &mut buffer,
        rows,
        cols,
        cols,
        1,
    ));
    row_major_to_py(py, rows, cols, &buffer)
}

/// A new C-order `rows x cols` array with the contents of a row-major buffer.
///
/// A plain copy into a fresh array: cheaper than rust-numpy's borrow-tracked write access or
/// an array owning a Rust buffer, and this runs at every control step.
pub fn row_major_to_py<'py>(
    py: Python<'py>,
    rows: usize,
    cols: usize,
    buffer: &[f64],
) -> PyResult<Bound<'py, PyArray2<f64>>> {
    let view = ArrayView2::from_shape((rows, cols), buffer)
        .map_err(|e| DimensionError::new_err(e.to_string()))?;
    Ok(PyArray2::from_array(py, &view))
}

/// A new 1-D float64 array with a copy of `x`.
pub fn slice_to_py<'py>(py: Python<'py>, x: &[f64]) -> Bound<'py, PyArray1<f64>> {
    PyArray1::from_slice(py, x)
}

/// A vector as a new float64 numpy array.
pub fn vec_to_py<'py>(py: Python<'py>, v: &DVector<f64>) -> Bound<'py, PyArray1<f64>> {
    slice_to_py(py, v.as_slice())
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

/// A contiguous float64 numpy vector, copied as is (no conversion and no borrow bookkeeping:
/// the copy is made before any Python code can run again); `None` for anything else.
fn fast_vec(obj: &Bound<'_, PyAny>) -> Option<DVector<f64>> {
    let array = obj.cast::<PyArray1<f64>>().ok()?;
    array.to_vec().ok().map(DVector::from_vec)
}

/// A C-contiguous float64 numpy matrix, copied into nalgebra's column order; `None` for
/// anything else.
fn fast_mat(obj: &Bound<'_, PyAny>) -> Option<DMatrix<f64>> {
    let array = obj.cast::<PyArray2<f64>>().ok()?;
    if !array.is_c_contiguous() {
        return None;
    }
    let (rows, cols) = (array.shape()[0], array.shape()[1]);
    let values = array.to_vec().ok()?;
    Some(DMatrix::from_row_slice(rows, cols, &values))
}

/// Any 1-D array-like of numbers as a vector (`what` names it in errors).
pub fn py_to_vec(obj: &Bound<'_, PyAny>, what: &str) -> PyResult<DVector<f64>> {
    if let Some(v) = fast_vec(obj) {
        return Ok(v);
    }
    let arr = as_f64_array(obj, what, 1)?;
    let arr: PyReadonlyArray1<f64> = arr.extract().map_err(|_| {
        DimensionError::new_err(format!(
            "{what} must be a 1-D array of floats, got shape {:?}",
            shape_of(obj)
        ))
    })?;
    Ok(DVector::from_iterator(
        arr.len(),
        arr.as_array().iter().copied(),
    ))
}

/// Any 2-D array-like of numbers as a matrix.
pub fn py_to_mat(obj: &Bound<'_, PyAny>, what: &str) -> PyResult<DMatrix<f64>> {
    if let Some(m) = fast_mat(obj) {
        return Ok(m);
    }
    let arr = as_f64_array(obj, what, 2)?;
    let arr: PyReadonlyArray2<f64> = arr.extract().map_err(|_| {
        DimensionError::new_err(format!(
            "{what} must be a 2-D array of floats, got shape {:?}",
            shape_of(obj)
        ))
    })?;
    let view = arr.as_array();
    let (r, c) = view.dim();
    Ok(DMatrix::from_fn(r, c, |i, j| view[[i, j]]))
}

/// `numpy.asarray(obj, dtype=float64)`, with an error naming `what` (an `ndim`-D array) when
/// it is not numeric.
fn as_f64_array<'py>(
    obj: &Bound<'py, PyAny>,
    what: &str,
    ndim: usize,
) -> PyResult<Bound<'py, PyAny>> {
    if obj.cast::<PyArray1<f64>>().is_ok() || obj.cast::<PyArray2<f64>>().is_ok() {
        return Ok(obj.clone());
    }
    let np = obj.py().import("numpy")?;
    np.call_method1("asarray", (obj, "float64")).map_err(|e| {
        InvalidArgumentError::new_err(format!(
            "{what} must be a {ndim}-D array of floats: it must be an array of numbers ({e})"
        ))
    })
}

fn shape_of(obj: &Bound<'_, PyAny>) -> Vec<usize> {
    obj.getattr("shape")
        .and_then(|s| s.extract())
        .unwrap_or_default()
}

/// A pose from Python: a `(position[3], rotation[3, 3])` tuple (as `Model.frame_pose` returns)
/// or a 4x4 homogeneous matrix. The rotation must be orthonormal with determinant +1 (within
/// 1e-6); NaN/inf raise `WbcError` naming `what`.
pub fn py_to_pose(obj: &Bound<'_, PyAny>, what: &str) -> PyResult<Isometry3<f64>> {
    let (p, r) = if let Ok((p, r)) = obj.extract::<(Bound<'_, PyAny>, Bound<'_, PyAny>)>() {
        // The names of the parts are formatted only when they are needed (errors, slow path).
        (
            match fast_vec(&p) {
                Some(v) => v,
                None => py_to_vec(&p, &format!("{what} position"))?,
            },
            match fast_mat(&r) {
                Some(m) => m,
                None => py_to_mat(&r, &format!("{what} rotation"))?,
            },
        )
    } else {
        let h = py_to_mat(obj, what).map_err(|_| {
            InvalidArgumentError::new_err(format!(
                "{what} must be a (position[3], rotation[3, 3]) tuple or a 4x4 homogeneous matrix"
            ))
        })?;
        if h.shape() != (4, 4) {
            return Err(DimensionError::new_err(format!(
                "{what} as a homogeneous matrix must be 4x4, got {}x{}",
                h.nrows(),
                h.ncols()
            )));
        }
        check_finite(what, h.as_slice())?;
        let last = [h[(3, 0)], h[(3, 1)], h[(3, 2)], h[(3, 3)]];
        if (last[0].abs() + last[1].abs() + last[2].abs() + (last[3] - 1.0).abs()) > 1e-9 {
            return Err(InvalidArgumentError::new_err(format!(
                "{what}: the last row of a homogeneous matrix must be [0, 0, 0, 1], got {last:?}"
            )));
        }
        (
            h.view((0, 3), (3, 1)).column(0).into_owned(),
            h.view((0, 0), (3, 3)).into_owned(),
        )
    };
    if p.len() != 3 {
        return Err(DimensionError::new_err(format!(
            "{what} position must have 3 entries, got {}",
            p.len()
        )));
    }
    if r.shape() != (3, 3) {
        return Err(DimensionError::new_err(format!(
            "{what} rotation must be 3x3, got {}x{}",
            r.nrows(),
            r.ncols()
        )));
    }
    if !p.iter().chain(r.iter()).all(|v| v.is_finite()) {
        check_finite(&format!("{what} position"), p.as_slice())?;
        check_finite(&format!("{what} rotation"), r.as_slice())?;
    }
    let r = Matrix3::from_iterator(r.iter().copied());
    let orthogonality = (r.transpose() * r - Matrix3::identity()).amax();
    if orthogonality > 1e-6 || r.determinant() <= 0.0 {
        return Err(InvalidArgumentError::new_err(format!(
            "{what} rotation is not a rotation matrix (max |RᵀR − I| = {orthogonality:e}, \
             det = {})",
            r.determinant()
        )));
    }
    let rotation = UnitQuaternion::from_rotation_matrix(&Rotation3::from_matrix_unchecked(r));
    Ok(Isometry3::from_parts(
        Translation3::new(p[0], p[1], p[2]),
        rotation,
    ))
}

/// A pose as a `(position[3], rotation[3, 3])` tuple of new float64 arrays (C order).
pub fn pose_to_py<'py>(py: Python<'py>, pose: &Isometry3<f64>) -> PyResult<Pose<'py>> {
    let rotation = pose.rotation.to_rotation_matrix();
    let rot = filled_matrix(py, 3, 3, |out| out.copy_from(rotation.matrix()))?;
    Ok((slice_to_py(py, pose.translation.vector.as_slice()), rot))
}

/// A pose for Python: (position [3], rotation matrix [3, 3]).
pub type Pose<'py> = (Bound<'py, PyArray1<f64>>, Bound<'py, PyArray2<f64>>);

/// A 3-vector from any 1-D array-like of 3 numbers, all finite.
pub fn py_to_vector3(obj: &Bound<'_, PyAny>, what: &str) -> PyResult<Vector3<f64>> {
    fixed_or_zeros(Some(obj), what)
}

/// A fixed-size vector of exactly `N` finite entries, or zeros when absent.
pub fn fixed_or_zeros<const N: usize>(
    obj: Option<&Bound<'_, PyAny>>,
    what: &str,
) -> PyResult<SVector<f64, N>> {
    match obj {
        Some(o) => Ok(SVector::from_column_slice(
            sized_vec(o, what, N)?.as_slice(),
        )),
        None => Ok(SVector::zeros()),
    }
}

/// A vector of exactly `n` finite entries.
pub fn sized_vec(obj: &Bound<'_, PyAny>, what: &str, n: usize) -> PyResult<DVector<f64>> {
    let v = py_to_vec(obj, what)?;
    if v.len() != n {
        return Err(DimensionError::new_err(format!(
            "{what} must have {n} entries, got {}",
            v.len()
        )));
    }
    check_finite(what, v.as_slice())?;
    Ok(v)
}

/// A vector of exactly `n` finite entries, or zeros when absent.
pub fn vector_or_zeros(
    obj: Option<&Bound<'_, PyAny>>,
    what: &str,
    n: usize,
) -> PyResult<DVector<f64>> {
    match obj {
        Some(o) => sized_vec(o, what, n),
        None => Ok(DVector::zeros(n)),
    }
}

/// An optional vector (`None` when absent).
pub fn optional_vec(obj: Option<&Bound<'_, PyAny>>, what: &str) -> PyResult<Option<DVector<f64>>> {
    obj.map(|o| py_to_vec(o, what)).transpose()
}

/// Error naming `what` and the index of the first NaN/inf entry.
pub fn check_finite(what: &str, values: &[f64]) -> PyResult<()> {
    match values.iter().position(|v| !v.is_finite()) {
        Some(i) => Err(NotFiniteError::new_err(format!(
            "{what}[{i}] is not finite ({})",
            values[i]
        ))),
        None => Ok(()),
    }
}
