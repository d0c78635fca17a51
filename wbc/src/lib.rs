//! # wbc — hierarchical whole-body control
//!
//! The core crate of WBC-Gym: a rigid-body [`model`] read from URDF (kinematics and dynamics in
//! MuJoCo's conventions) and the QP [`solvers`] that resolve stacks of prioritised tasks.
//! No Python here: the bindings live in the `wbc-python` crate.

pub mod model;
pub mod solvers;
