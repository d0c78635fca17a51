//! Acceleration-level tasks: `x = qddot` (or any affine variable `y` of size `nv` holding
//! `qddot`).
//!
//! Every task here writes rows `A qddot ≈ b` with `A` the Jacobian of a task quantity `s(q)`
//! and `b = s̈_ref + Kd (ṡ_ref − ṡ) + λ Kp (s_ref − s) − J̇ v` (OpenSoT's convention): `A qddot = b`
//! makes the error `e = s_ref − s` obey `ë + Kd ė + λ Kp e = 0`. [`Gains`] holds `Kp` and `Kd`
//! (scalars, diagonals or full symmetric positive semidefinite matrices); by default
//! `Kp = 100 s⁻²` and `Kd = 2 √Kp` (critically damped), and `Kd` keeps following `Kp` until it
//! is set itself. `λ` is the task's `lambda` (1 by default) and scales the stiffness only.
//!
//! Type-specific setters (`set_reference`, `gains_mut`, …) are reached through
//! [`Task::kernel_as`](crate::tasks::Task::kernel_as). [`computed_torque()`] turns the solution
//! into joint torques. The same kernels work on a floating base (the Jacobians, `J̇ v` and
//! `ṡ = J v` are those of the model), with the base left free by [`Postural`]. On a floating
//! base, [`Contact`] keeps contact points (or surfaces) from accelerating and
//! [`AngularMomentum`] drives the centroidal angular momentum; the contact wrenches are further
//! variables of `x`, tied to `qddot` by
//! [`DynamicFeasibility`](crate::constraints::acceleration::DynamicFeasibility).

/// The `compute_error` and `compute_jacobian` of a [`TaskKernel`](crate::tasks::TaskKernel)
/// impl whose task quantity is that of the velocity-level kernel in its field `$inner`: its
/// error and Jacobian are the inner kernel's (the acceleration law is the kernel's own `law`).
macro_rules! kinematics_of {
    ($inner:ident) => {
        fn compute_error(
            &mut self,
            model: &$crate::model::Model,
            data: &mut $crate::model::Data,
            error: &mut ::nalgebra::DVector<f64>,
        ) -> Result<(), $crate::error::WbcError> {
            self.$inner.compute_error(model, data, error)
        }

        fn compute_jacobian(
            &mut self,
            model: &$crate::model::Model,
            data: &mut $crate::model::Data,
            jacobian: &mut ::nalgebra::DMatrix<f64>,
        ) -> Result<(), $crate::error::WbcError> {
            self.$inner.compute_jacobian(model, data, jacobian)
        }
    };
}

pub mod angular_momentum;
pub mod cartesian;
pub mod com;
pub mod computed_torque;
pub mod contact;
pub mod gains;
pub mod postural;

pub use angular_momentum::{AngularMomentum, DEFAULT_MOMENTUM_KD};
pub use cartesian::Cartesian;
pub use com::CoM;
pub use computed_torque::{computed_torque, computed_torque_into};
pub use contact::Contact;
pub use gains::{Gains, DEFAULT_KP};
pub use postural::Postural;
