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

use nalgebra::DMatrix;

/// `A_y` of a task with one row per movable joint: row `j` selects the velocity index
/// `v_index[j]` of joint `j`.
pub(crate) fn select_joints(v_index: &[usize], jacobian: &mut DMatrix<f64>) {
    jacobian.fill(0.0);
    for (row, &vi) in v_index.iter().enumerate() {
        jacobian[(row, vi)] = 1.0;
    }
}
