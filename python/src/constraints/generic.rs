//! `wbc.constraints.GenericConstraint` and `wbc.constraints.Bounds`: constant rows
//! (`wbc::constraints::generic`).

use pyo3::prelude::*;

use wbc::constraints::generic::{Bounds, GenericConstraint};
use wbc::constraints::Constraint;

use crate::constraints::{updated_model_free, PyConstraint};
use crate::convert::{py_to_mat, py_to_vec};
use crate::errors::to_py_err;
use crate::signature::Args;
use crate::variables::variable_or_identity;

/// A model-free constraint object of `kernel` on the `variable` argument (default: `x`, of
/// `n` entries), named by the `name` argument.
fn model_free(
    args: &Args<'_>,
    kernel: impl wbc::constraints::ConstraintKernel,
    n: usize,
) -> PyResult<PyConstraint> {
    let variable = variable_or_identity(args.opt("variable")?, n);
    let c = Constraint::new(args.name()?, Box::new(kernel), variable).map_err(to_py_err)?;
    updated_model_free(c)
}

/// `GenericConstraint(c, l, u, variable=None, name=None)`: constant rows `l <= C y <= u`
/// (the name defaults to `"GenericConstraint"`).
#[pyclass(name = "GenericConstraint", module = "wbc.constraints", extends = PyConstraint, subclass)]
pub struct PyGenericConstraint;

py_methods! {
    impl PyGenericConstraint;

    new(args: "(c, l, u, variable=None, name=None)") {
        let c = py_to_mat(&args.get::<Bound<'_, PyAny>>("c")?, "C")?;
        let n = c.ncols();
        let l = py_to_vec(&args.get::<Bound<'_, PyAny>>("l")?, "l")?;
        let u = py_to_vec(&args.get::<Bound<'_, PyAny>>("u")?, "u")?;
        let kernel = GenericConstraint::new(c, l, u).map_err(to_py_err)?;
        Ok(PyClassInitializer::from(model_free(&args, kernel, n)?).add_subclass(Self))
    }
}

/// `Bounds(l, u, variable=None, name=None)`: `l <= y <= u` (the name defaults to `"Bounds"`).
#[pyclass(name = "Bounds", module = "wbc.constraints", extends = PyConstraint, subclass)]
pub struct PyBounds;

py_methods! {
    impl PyBounds;

    new(args: "(l, u, variable=None, name=None)") {
        let l = py_to_vec(&args.get::<Bound<'_, PyAny>>("l")?, "l")?;
        let n = l.len();
        let u = py_to_vec(&args.get::<Bound<'_, PyAny>>("u")?, "u")?;
        let kernel = Bounds::new(l, u).map_err(to_py_err)?;
        Ok(PyClassInitializer::from(model_free(&args, kernel, n)?).add_subclass(Self))
    }
}

/// Add `GenericConstraint` and `Bounds` to the module.
pub fn register(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add_class::<PyGenericConstraint>()?;
    m.add_class::<PyBounds>()
}
