//! Force-level constraints: on a contact variable `y` (a force `f`, 3 entries, or a wrench
//! `[f; τ]`, 6 entries, world axes; see [`ContactPoint`](crate::contact::ContactPoint)).
//!
//! - [`FrictionCone`]: `‖f_t‖ ≤ μ f_n` about a contact normal, as a linearised pyramid of a
//!   chosen number of faces inscribed in the cone (rows, for `active_set`) or as the exact
//!   second-order cone (for `clarabel`).
//! - [`CoP`]: the centre of pressure of a surface contact inside a rectangle of the sole.
//! - [`NormalTorque`]: the moment about the normal of a rectangular surface contact within
//!   the bounds friction can hold (Caron, Pham, Nakamura, ICRA 2015).
//! - [`WrenchLimits`]: minimum and maximum normal force, and zero wrench for a contact that is
//!   switched off.
//!
//! [`CoP`] and [`NormalTorque`] are written in the contact frame's axes (its z axis is the
//! surface normal), re-read from the model at every update ([`LocalWrenchRows`]).

pub mod cop;
pub mod friction_cone;
pub mod local_wrench_rows;
pub mod normal_torque;
pub mod wrench_limits;

pub use cop::{CoP, Rectangle};
pub use friction_cone::{ConeApproximation, FrictionCone};
pub use local_wrench_rows::LocalWrenchRows;
pub use normal_torque::NormalTorque;
pub use wrench_limits::WrenchLimits;

use nalgebra::{Unit, Vector3};

use crate::checks::check_finite;
use crate::contact::ContactKind;
use crate::error::WbcError;

/// The contact kind of a force variable of `dim` entries (3 or 6), for the error message of
/// the constraint `what`.
pub(crate) fn force_kind(what: &str, dim: usize) -> Result<ContactKind, WbcError> {
    ContactKind::from_dim(dim, &format!("the variable of {what}"))
}

/// A unit normal from a finite non-zero vector.
pub(crate) fn unit_normal(what: &str, n: &Vector3<f64>) -> Result<Unit<Vector3<f64>>, WbcError> {
    check_finite(what, n.as_slice())?;
    Unit::try_new(*n, 1e-12).ok_or_else(|| WbcError::InvalidParameter {
        what: what.into(),
        value: n.norm(),
        requirement: "a non-zero vector (its norm is given)",
    })
}

/// Two unit tangents `t₁, t₂` with `(t₁, t₂, n)` right-handed and orthonormal.
pub(crate) fn tangents(n: &Unit<Vector3<f64>>) -> (Vector3<f64>, Vector3<f64>) {
    // The axis least aligned with n gives a well-conditioned first tangent.
    let a = n.iamin();
    let mut e = Vector3::zeros();
    e[a] = 1.0;
    let t1 = (e - n.as_ref() * n.dot(&e)).normalize();
    let t2 = n.cross(&t1);
    (t1, t2)
}
