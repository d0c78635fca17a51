//! Methods that delegate to a task's or constraint's kernel: a class's one-line
//! `fn get_error() => error;` entries of [`py_methods!`] reach the kernel through [`call`] and
//! hand its value to Python through [`IntoPython`].

use nalgebra::{Dim, IsContiguous, Isometry3, Matrix, RawStorage, U1};
use pyo3::prelude::*;
use pyo3::{IntoPyObjectExt, PyClass};

use wbc::constraints::ConstraintKernel;
use wbc::tasks::TaskKernel;
use wbc::WbcError;

use crate::constraints::{constraint_kernel, PyConstraint};
use crate::convert::{pose_to_py, slice_to_py};
use crate::errors::to_py_err;
use crate::tasks::{task_kernel, PyTask};

/// A binding base class whose objects hold a kernel of type `K`: `wbc.Task` (task kernels) and
/// `wbc.Constraint` (constraint kernels).
pub(crate) trait Holds<K>: PyClass {
    /// Run `f` on the kernel (an internal error when the object holds another kernel type).
    fn on_kernel<R>(&self, f: impl FnOnce(&mut K) -> R) -> PyResult<R>;
}

impl<K: TaskKernel> Holds<K> for PyTask {
    fn on_kernel<R>(&self, f: impl FnOnce(&mut K) -> R) -> PyResult<R> {
        task_kernel(self, f)
    }
}

impl<K: ConstraintKernel> Holds<K> for PyConstraint {
    fn on_kernel<R>(&self, f: impl FnOnce(&mut K) -> R) -> PyResult<R> {
        constraint_kernel(self, f)
    }
}

/// `f` on the kernel `K` that the `H` part of `obj` (an instance of a subclass of `H`, at any
/// depth) holds.
pub(crate) fn call<'py, H: Holds<K>, K>(
    obj: &Bound<'py, PyAny>,
    f: impl FnOnce(&mut K) -> PyResult<Bound<'py, PyAny>>,
) -> PyResult<Bound<'py, PyAny>> {
    obj.cast::<H>()?.borrow().on_kernel(f)?
}

/// What a kernel's accessor or setter returns, as the Python object a binding method returns.
pub(crate) trait IntoPython {
    /// The value as a Python object.
    fn into_python(self, py: Python<'_>) -> PyResult<Bound<'_, PyAny>>;
}

/// A setter's `()`: `None`.
impl IntoPython for () {
    fn into_python(self, py: Python<'_>) -> PyResult<Bound<'_, PyAny>> {
        Ok(py.None().into_bound(py))
    }
}

/// A fallible accessor or setter: its value, or the Python exception of its error.
impl<T: IntoPython> IntoPython for Result<T, WbcError> {
    fn into_python(self, py: Python<'_>) -> PyResult<Bound<'_, PyAny>> {
        self.map_err(to_py_err)?.into_python(py)
    }
}

/// A column vector (fixed or dynamic size): a new 1-D float64 array.
impl<R: Dim, S: RawStorage<f64, R> + IsContiguous> IntoPython for &Matrix<f64, R, U1, S> {
    fn into_python(self, py: Python<'_>) -> PyResult<Bound<'_, PyAny>> {
        Ok(slice_to_py(py, self.as_slice()).into_any())
    }
}

/// A column vector returned by value: as a borrowed one.
impl<R: Dim, S: RawStorage<f64, R> + IsContiguous> IntoPython for Matrix<f64, R, U1, S> {
    fn into_python(self, py: Python<'_>) -> PyResult<Bound<'_, PyAny>> {
        (&self).into_python(py)
    }
}

/// A buffer: a new 1-D float64 array.
impl IntoPython for &[f64] {
    fn into_python(self, py: Python<'_>) -> PyResult<Bound<'_, PyAny>> {
        Ok(slice_to_py(py, self).into_any())
    }
}

/// A pose: the `(position[3], rotation[3, 3])` tuple.
impl IntoPython for &Isometry3<f64> {
    fn into_python(self, py: Python<'_>) -> PyResult<Bound<'_, PyAny>> {
        pose_to_py(py, self)?.into_bound_py_any(py)
    }
}

/// Values pyo3 converts itself.
macro_rules! into_python_by_pyo3 {
    ($($t:ty),*) => {
        $(
            impl IntoPython for $t {
                fn into_python(self, py: Python<'_>) -> PyResult<Bound<'_, PyAny>> {
                    self.into_bound_py_any(py)
                }
            }
        )*
    };
}

into_python_by_pyo3!(f64, bool, (f64, f64), Vec<(String, String)>);
