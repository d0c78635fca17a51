//! Centre-of-mass task at acceleration level.

use nalgebra::Vector3;

use super::gains::{Gains, DEFAULT_KP};
use crate::checks::check_finite;
use crate::error::WbcError;
use crate::model::{com_jdot_v, Data, Model};
use crate::tasks::{velocity, Law, TaskKernel};

/// `J_c qddot ≈ a_ref + Kd (v_ref − ċ) + λ Kp (c_ref − c) − J̇_c v` (3 rows, world axes),
/// with `ċ = J_c v`.
///
/// The CoM is that of every body, the root included (MuJoCo's `subtree_com[0]`). Gains:
/// [`Gains`] on 3 rows (`Kp = 100`, `Kd = 2 √Kp` until set); `λ` (the task's `lambda`)
/// multiplies `Kp`. A new task holds the CoM of `data` with zero reference velocity and
/// acceleration.
pub struct CoM {
    /// The velocity-level task: reference position and velocity, CoM, Jacobian.
    position: velocity::CoM,
    gains: Gains,
    acceleration_ref: Vector3<f64>,
    velocity: Vector3<f64>,
    velocity_error: Vector3<f64>,
    feed_forward: Vector3<f64>,
}

impl CoM {
    /// Task holding the CoM of `data`.
    pub fn new(model: &Model, data: &Data) -> Result<Self, WbcError> {
        Ok(Self {
            position: velocity::CoM::new(model, data),
            gains: Gains::new(3, DEFAULT_KP)?,
            acceleration_ref: Vector3::zeros(),
            velocity: Vector3::zeros(),
            velocity_error: Vector3::zeros(),
            feed_forward: Vector3::zeros(),
        })
    }

    /// Set the reference position, velocity and acceleration (world axes).
    pub fn set_reference(
        &mut self,
        com: &Vector3<f64>,
        velocity: &Vector3<f64>,
        acceleration: &Vector3<f64>,
    ) -> Result<(), WbcError> {
        check_finite("CoM reference", com.as_slice())?;
        check_finite("CoM reference velocity", velocity.as_slice())?;
        check_finite("CoM reference acceleration", acceleration.as_slice())?;
        self.position.set_reference_with_velocity(com, velocity)?;
        self.acceleration_ref = *acceleration;
        Ok(())
    }

    /// Set the reference position with zero reference velocity and acceleration.
    pub fn set_position_reference(&mut self, com: &Vector3<f64>) -> Result<(), WbcError> {
        self.set_reference(com, &Vector3::zeros(), &Vector3::zeros())
    }

    /// The reference position.
    pub fn reference(&self) -> &Vector3<f64> {
        self.position.reference()
    }

    /// The gains.
    pub fn gains(&self) -> &Gains {
        &self.gains
    }

    /// The gains, to set `Kp` and `Kd`.
    pub fn gains_mut(&mut self) -> &mut Gains {
        &mut self.gains
    }

    /// The CoM at the last update.
    pub fn actual_position(&self) -> &Vector3<f64> {
        self.position.actual_position()
    }

    /// The CoM velocity `J_c v` at the last update.
    pub fn actual_velocity(&self) -> &Vector3<f64> {
        &self.velocity
    }

    /// `c_ref − c` at the last update.
    pub fn error(&self) -> Vector3<f64> {
        self.position.error()
    }
}

impl TaskKernel for CoM {
    fn kind(&self) -> &'static str {
        "CoM"
    }

    fn rows(&self) -> usize {
        3
    }

    fn variable_size(&self) -> usize {
        self.position.variable_size()
    }

    kinematics_of!(position);

    fn law(&mut self, model: &Model, data: &mut Data) -> Result<Law<'_>, WbcError> {
        let jacobian = self.position.jacobian();
        self.velocity = Vector3::zeros();
        for (j, vj) in data.v().iter().enumerate() {
            self.velocity += jacobian.fixed_view::<3, 1>(0, j) * *vj;
        }
        let drift = com_jdot_v(model, data);
        self.velocity_error = self.position.reference_velocity() - self.velocity;
        self.feed_forward = self.acceleration_ref - drift;
        Ok(Law::Acceleration {
            gains: &self.gains,
            velocity_error: self.velocity_error.as_slice(),
            feed_forward: self.feed_forward.as_slice(),
        })
    }
}
