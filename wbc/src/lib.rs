//! # wbc — hierarchical whole-body control
//!
//! The core crate of WBC-Gym: a rigid-body [`model`] read from URDF (kinematics and dynamics in
//! MuJoCo's conventions), OpenSoT's concepts — [`tasks`], [`constraints`], [`variables`] and the
//! [`stack`] algebra — and the [`solvers`] that resolve stacks of prioritised tasks as QPs.
//! No Python here: the bindings live in the `wbc-python` crate.

mod checks;
pub mod constraints;
pub mod contact;
pub mod downcast;
pub mod error;
pub mod geometry;
mod matrix;
pub mod model;
pub mod problem;
pub mod solvers;
pub mod stack;
pub mod tasks;
pub mod variables;

pub use error::WbcError;
