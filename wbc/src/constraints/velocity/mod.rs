//! Velocity-level constraints: `x = qdot` (or any affine variable `y` of size `nv` holding
//! `qdot`).
//!
//! Limits on joints ([`JointLimits`], [`VelocityLimits`]) are bounds on the variable and touch
//! only the movable joints' velocity indices (the floating base is unbounded). Constraints on
//! distances ([`CartesianPosition`], [`CollisionAvoidance`]) are general rows, one per
//! half-space or pair, whose count never changes after construction.

pub mod cartesian_position;
pub mod collision_avoidance;
pub mod joint_limits;
pub mod velocity_limits;

pub use crate::geometry::Capsule;
pub use cartesian_position::CartesianPosition;
pub use collision_avoidance::{CollisionAvoidance, DamperParameters, Obstacle, Shape};
pub use joint_limits::JointLimits;
pub use velocity_limits::VelocityLimits;
