//! Velocity-level tasks: `x = qdot` (or any affine variable `y` of size `nv` holding `qdot`).
//!
//! Every task here writes rows `A qdot ≈ b` with `A` the Jacobian of a task quantity `s(q)`
//! and `b = lambda · (s_ref − s) + ṡ_ref` (OpenSoT's convention): one control step of length
//! `dt` moves `s` by `dt · A qdot`, so `lambda · dt ≤ 1` gives a stable first-order decay of the
//! error. Rows are `[linear; angular]` where both appear.
//!
//! Constructors take the [`Model`] (to resolve frame names, sizes and limits) and, where a
//! task has a reference, the [`Data`](crate::model::Data) of the current state, so that a new
//! task holds the robot where it is. Type-specific setters (`set_reference`, …) are reached through
//! [`Task::kernel_as`](crate::tasks::Task::kernel_as).
//!
//! On a floating base the variable is the full `qdot` (`nv`); tasks on joint space
//! ([`Postural`], [`MinimumEffort`], [`Manipulability`]) have one row per movable joint and
//! touch only the joints' velocity indices.

pub mod angular_momentum;
pub mod cartesian;
pub mod com;
pub mod gaze;
pub mod gradient;
pub mod manipulability;
pub mod minimum_effort;
pub mod orientation;
pub mod postural;

pub use angular_momentum::AngularMomentum;
pub use cartesian::Cartesian;
pub use com::CoM;
pub use gaze::Gaze;
pub use manipulability::Manipulability;
pub use minimum_effort::MinimumEffort;
pub use orientation::orientation_error;
pub use postural::Postural;

use crate::error::WbcError;
use crate::model::Model;
use crate::variables::check_finite;

/// Error unless `values` has `len` finite entries.
pub(crate) fn check_vector(what: &str, values: &[f64], len: usize) -> Result<(), WbcError> {
    if values.len() != len {
        return Err(WbcError::Dimension {
            what: what.into(),
            got: values.len().to_string(),
            expected: len.to_string(),
        });
    }
    check_finite(what, values)
}

/// Error unless `value` is finite and `> 0`.
pub(crate) fn check_positive(what: &str, value: f64) -> Result<(), WbcError> {
    if value.is_finite() && value > 0.0 {
        Ok(())
    } else {
        Err(WbcError::InvalidArgument(format!(
            "{what} must be finite and > 0, got {value}"
        )))
    }
}

/// Velocity index of every movable joint (`joint_v_index(j)` for `j` in joint order).
pub(crate) fn joint_v_indices(model: &Model) -> Vec<usize> {
    (0..model.joint_names().len())
        .map(|j| model.joint_v_index(j))
        .collect()
}
