//! `wbc.constraints.force`: constraints on contact force variables (a point contact's force,
//! 3 entries, or a surface contact's wrench `[f; τ]`, 6 entries, world axes) as subclasses of
//! `wbc.Constraint`: `FrictionCone`, `CoP`, `NormalTorque`, `WrenchLimits`.
//!
//! Like the other constraints, each keeps its `wbc.Model` (CoP and NormalTorque re-read the
//! contact frame's orientation at every update) and is updated once at construction.

use nalgebra::Vector3;
use pyo3::prelude::*;

use wbc::constraints::force::{
    CoP, ConeApproximation, FrictionCone, LocalWrenchRows, NormalTorque, Rectangle, WrenchLimits,
};

use crate::constraints::{
    constraint_kernel as with_kernel, new_constraint, try_constraint_kernel as try_with_kernel,
    PyConstraint,
};
use crate::contact::contact_point;
use crate::convert::py_to_vector3;
use crate::errors::to_py_err;
use crate::variables::PyAffineHelper;

/// A normal from Python (`+z` when omitted).
fn normal_or_z(normal: Option<&Bound<'_, PyAny>>, what: &str) -> PyResult<Vector3<f64>> {
    normal.map_or(Ok(Vector3::z()), |n| py_to_vector3(n, what))
}

/// `FrictionCone(model, variable, mu, normal=None, faces=4, exact=False, name=None)`: Coulomb
/// friction `‖f_t‖ ≤ mu f_n` about the unit `normal` (world axes, `+z` by default) on the force
/// part (first 3 entries) of a contact variable.
///
/// By default a pyramid of `faces` planes inscribed in the cone (rows; every admitted force is
/// inside the exact cone). `exact=True` gives the exact second-order cone instead, which only
/// the `"clarabel"` back-end accepts (`active_set` refuses it with a clear error).
#[pyclass(name = "FrictionCone", module = "wbc.constraints.force", extends = PyConstraint, subclass)]
pub struct PyFrictionCone;

py_methods! {
    impl PyFrictionCone;

    new(args: "(model, variable, mu, normal=None, faces=4, exact=False, name=None)", opensot: "(name, variable, model, mu, normal, faces, exact)") {
        let model = args.model()?;
        let variable: PyAffineHelper = args.get("variable")?;
        let mu: f64 = args.get("mu")?;
        let approximation = if args.or("exact", false)? {
            ConeApproximation::Exact
        } else {
            ConeApproximation::Pyramid {
                faces: args.or("faces", 4)?,
            }
        };
        let n = normal_or_z(args.any("normal"), "FrictionCone normal")?;
        let dim = variable.inner.output_size();
        let kernel = FrictionCone::new(dim, mu, &n, approximation).map_err(to_py_err)?;
        let base = new_constraint(&model, args.name()?, kernel, Some(variable))?;
        Ok(PyClassInitializer::from(base).add_subclass(Self))
    }

    kernel FrictionCone in PyConstraint {
        /// Set the friction coefficient (> 0).
        fn set_mu(mu: f64) => set_mu;
        /// The friction coefficient.
        #[getter]
        fn mu() => mu;
    }

    /// Set the contact normal (3, world axes; normalised).
    fn set_normal(slf: PyRef<'_, Self>, normal: &Bound<'_, PyAny>) -> PyResult<()> {
        let n = py_to_vector3(normal, "FrictionCone normal")?;
        try_with_kernel(slf.as_super(), |k: &mut FrictionCone| k.set_normal(&n))
    }

    /// Whether this is the exact second-order cone (else the pyramid).
    #[getter]
    fn exact(slf: PyRef<'_, Self>) -> PyResult<bool> {
        with_kernel(slf.as_super(), |k: &mut FrictionCone| {
            k.approximation() == ConeApproximation::Exact
        })
    }
}

/// `CoP(model, variable, frame, x_min, x_max, y_min, y_max, offset=None, name=None)`: the centre of
/// pressure of a surface contact's wrench (6-entry variable, world axes, about the point at
/// `offset` from `frame`) inside the rectangle `[x_min, x_max] x [y_min, y_max]` of the frame's
/// x and y axes (its z axis is the sole's normal), re-read from the model at every update.
#[pyclass(name = "CoP", module = "wbc.constraints.force", extends = PyConstraint, subclass)]
pub struct PyCoP;

py_methods! {
    impl PyCoP;

    new(args: "(model, variable, frame, x_min, x_max, y_min, y_max, offset=None, name=None)", opensot: "(name, variable, model, frame, x_min, x_max, y_min, y_max, offset)") {
        let model = args.model()?;
        let variable: PyAffineHelper = args.get("variable")?;
        let frame: String = args.get("frame")?;
        let point = contact_point(&model.borrow().model, &frame, args.any("offset"), true)?;
        let rectangle = Rectangle {
            x_min: args.get("x_min")?,
            x_max: args.get("x_max")?,
            y_min: args.get("y_min")?,
            y_max: args.get("y_max")?,
        };
        let kernel = CoP::kernel(point, rectangle).map_err(to_py_err)?;
        let base = new_constraint(&model, args.name()?, kernel, Some(variable))?;
        Ok(PyClassInitializer::from(base).add_subclass(Self))
    }

    /// Move the rectangle (frame axes, relative to the contact point).
    fn set_rectangle(
        slf: PyRef<'_, Self>,
        x_min: f64,
        x_max: f64,
        y_min: f64,
        y_max: f64,
    ) -> PyResult<()> {
        let r = Rectangle {
            x_min,
            x_max,
            y_min,
            y_max,
        };
        try_with_kernel(slf.as_super(), |k: &mut LocalWrenchRows| {
            CoP::set_rectangle(k, r)
        })
    }
}

/// `NormalTorque(model, variable, frame, x, y, mu, offset=None, name=None)`: the moment about the
/// normal of a rectangular surface contact (half-sizes `x`, `y` in the frame's axes, centred on
/// the contact point) within what friction `mu` at its corners can hold (Caron, Pham, Nakamura,
/// ICRA 2015; `mu` of a square pyramid `|f_x|, |f_y| <= mu f_z` at each corner): 8 rows.
#[pyclass(name = "NormalTorque", module = "wbc.constraints.force", extends = PyConstraint, subclass)]
pub struct PyNormalTorque;

py_methods! {
    impl PyNormalTorque;

    new(args: "(model, variable, frame, x, y, mu, offset=None, name=None)", opensot: "(name, variable, model, frame, x, y, mu, offset)") {
        let model = args.model()?;
        let variable: PyAffineHelper = args.get("variable")?;
        let frame: String = args.get("frame")?;
        let point = contact_point(&model.borrow().model, &frame, args.any("offset"), true)?;
        let (x, y, mu): (f64, f64, f64) = (args.get("x")?, args.get("y")?, args.get("mu")?);
        let kernel = NormalTorque::kernel(point, x, y, mu).map_err(to_py_err)?;
        let base = new_constraint(&model, args.name()?, kernel, Some(variable))?;
        Ok(PyClassInitializer::from(base).add_subclass(Self))
    }

    /// Change the half-sizes and the friction coefficient.
    fn set_parameters(slf: PyRef<'_, Self>, x: f64, y: f64, mu: f64) -> PyResult<()> {
        try_with_kernel(slf.as_super(), |k: &mut LocalWrenchRows| {
            NormalTorque::set_parameters(k, x, y, mu)
        })
    }
}

/// `WrenchLimits(model, variable, f_min=0.0, f_max=None, normal=None, name=None)`:
/// `f_min <= n·f <= f_max` on the force part of a contact variable (`n` world axes, `+z` by
/// default); `set_released(True)` switches the contact off (zero force/wrench) without
/// changing the number of rows.
#[pyclass(name = "WrenchLimits", module = "wbc.constraints.force", extends = PyConstraint, subclass)]
pub struct PyWrenchLimits;

py_methods! {
    impl PyWrenchLimits;

    new(args: "(model, variable, f_min=0.0, f_max=None, normal=None, name=None)", opensot: "(name, variable, model, f_min, f_max, normal)") {
        let model = args.model()?;
        let variable: PyAffineHelper = args.get("variable")?;
        let n = normal_or_z(args.any("normal"), "WrenchLimits normal")?;
        let dim = variable.inner.output_size();
        let (f_min, f_max) = (args.or("f_min", 0.0)?, args.or("f_max", f64::INFINITY)?);
        let kernel = WrenchLimits::new(dim, &n, f_min, f_max).map_err(to_py_err)?;
        let base = new_constraint(&model, args.name()?, kernel, Some(variable))?;
        Ok(PyClassInitializer::from(base).add_subclass(Self))
    }

    kernel WrenchLimits in PyConstraint {
        /// Set the normal-force limits (`0 <= f_min <= f_max`).
        fn set_limits(f_min: f64, f_max: f64) => set_limits;
        /// Switch the contact off (`True`: zero wrench) or on again (`False`).
        fn set_released(released: bool) => set_released;
        /// Whether the contact is switched off.
        #[getter]
        fn released() => is_released;
        /// `(f_min, f_max)`.
        #[getter]
        fn limits() => limits;
    }
}

pub fn register(m: &Bound<'_, PyModule>) -> PyResult<()> {
    let sub = PyModule::new(m.py(), "constraints_force")?;
    sub.add_class::<PyFrictionCone>()?;
    sub.add_class::<PyCoP>()?;
    sub.add_class::<PyNormalTorque>()?;
    sub.add_class::<PyWrenchLimits>()?;
    m.add_submodule(&sub)?;
    Ok(())
}
