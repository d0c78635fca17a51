//! Acceleration-level constraints: `x = qddot` (or any affine variable `y` holding `qddot`,
//! and contact forces for [`TorqueLimits`] and [`DynamicFeasibility`]).
//!
//! Discrete-time limits are written for MuJoCo's semi-implicit Euler integrator
//! (`v⁺ = v + dt·qddot`, `q⁺ = q + dt·v⁺`), so that they hold exactly at the next physics
//! step: [`JointLimits`] (viability bounds that never become infeasible near the limits) and
//! [`VelocityLimits`] are bounds on the joints' accelerations (the floating base is
//! unbounded); [`TorqueLimits`] and [`CollisionAvoidance`] are general rows whose count never
//! changes after construction. [`DynamicFeasibility`] keeps the six floating-base rows of the
//! equations of motion ([`EquationsOfMotion`]) with the contact wrenches in `y`.

pub mod collision_avoidance;
pub mod dynamic_feasibility;
pub mod equations_of_motion;
pub mod joint_limits;
pub mod torque_limits;
pub mod velocity_limits;

pub use crate::geometry::collision_pairs::{Obstacle, Shape};
pub use crate::geometry::distance::Capsule;
pub use collision_avoidance::{AccelerationDamper, CollisionAvoidance};
pub use dynamic_feasibility::DynamicFeasibility;
pub use equations_of_motion::EquationsOfMotion;
pub use joint_limits::{max_next_velocity, viable_acceleration_bounds, JointLimits};
pub use torque_limits::TorqueLimits;
pub use velocity_limits::VelocityLimits;
