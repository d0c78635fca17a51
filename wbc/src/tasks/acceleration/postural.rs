//! Postural task at acceleration level: the movable joints towards a reference trajectory.

use nalgebra::DVector;

use super::gains::{Gains, DEFAULT_KP};
use crate::checks::check_vector;
use crate::error::WbcError;
use crate::model::{Data, Model};
use crate::tasks::{velocity, Law, TaskKernel};

/// `qddot_j ≈ qdd_ref + Kd (qd_ref − qd) + λ Kp (q_ref − q)` on the movable joints.
///
/// One row per movable joint: `A` selects the joints' velocity indices (`A = I` on a fixed
/// base; on a floating base the base is left free). Continuous joints use the plain
/// difference `q_ref − q`. Gains: [`Gains`] on as many rows as joints (`Kp = 100`,
/// `Kd = 2 √Kp` until set); `λ` (the task's `lambda`) multiplies `Kp`. A new task holds the
/// joint positions of `data` with zero reference velocity and acceleration.
pub struct Postural {
    /// The velocity-level task: reference positions and velocities, error and rows.
    joints: velocity::Postural,
    gains: Gains,
    acceleration_ref: DVector<f64>,
    velocity_error: DVector<f64>,
}

impl Postural {
    /// Task on every movable joint, holding the joint positions of `data`.
    pub fn new(model: &Model, data: &Data) -> Result<Self, WbcError> {
        let nj = model.joint_names().len();
        Ok(Self {
            joints: velocity::Postural::new(model, data),
            gains: Gains::new(nj, DEFAULT_KP)?,
            acceleration_ref: DVector::zeros(nj),
            velocity_error: DVector::zeros(nj),
        })
    }

    /// Set the reference positions, velocities and accelerations of the movable joints.
    ///
    /// `q_ref` has one entry per movable joint (`joint_names` order) or is a whole
    /// configuration (size `nq`, whose base part is ignored); `qd_ref` and `qdd_ref` have one
    /// entry per movable joint.
    pub fn set_reference(
        &mut self,
        q_ref: &[f64],
        qd_ref: &[f64],
        qdd_ref: &[f64],
    ) -> Result<(), WbcError> {
        self.joints.checked_reference(q_ref, qd_ref)?;
        check_vector(
            "Postural reference acceleration",
            qdd_ref,
            self.acceleration_ref.len(),
        )?;
        self.joints.set_reference_with_velocity(q_ref, qd_ref)?;
        self.acceleration_ref.copy_from_slice(qdd_ref);
        Ok(())
    }

    /// Set the reference positions with zero reference velocity and acceleration.
    pub fn set_position_reference(&mut self, q_ref: &[f64]) -> Result<(), WbcError> {
        let zeros = vec![0.0; self.acceleration_ref.len()];
        self.set_reference(q_ref, &zeros, &zeros)
    }

    /// The reference joint positions.
    pub fn reference(&self) -> &DVector<f64> {
        self.joints.reference()
    }

    /// The reference joint velocities.
    pub fn reference_velocity(&self) -> &DVector<f64> {
        self.joints.reference_velocity()
    }

    /// The reference joint accelerations.
    pub fn reference_acceleration(&self) -> &DVector<f64> {
        &self.acceleration_ref
    }

    /// The gains.
    pub fn gains(&self) -> &Gains {
        &self.gains
    }

    /// The gains, to set `Kp` and `Kd`.
    pub fn gains_mut(&mut self) -> &mut Gains {
        &mut self.gains
    }

    /// `q_ref − q` on the movable joints at the last update.
    pub fn error(&self) -> &DVector<f64> {
        self.joints.error()
    }

    /// `qd_ref − qd` on the movable joints at the last update.
    pub fn velocity_error(&self) -> &DVector<f64> {
        &self.velocity_error
    }
}

impl TaskKernel for Postural {
    fn kind(&self) -> &'static str {
        "Postural"
    }

    fn rows(&self) -> usize {
        self.joints.rows()
    }

    fn variable_size(&self) -> usize {
        self.joints.variable_size()
    }

    kinematics_of!(joints);

    fn law(&mut self, _model: &Model, data: &mut Data) -> Result<Law<'_>, WbcError> {
        let velocity_ref = self.joints.reference_velocity();
        for (row, &vi) in self.joints.v_index().iter().enumerate() {
            self.velocity_error[row] = velocity_ref[row] - data.v()[vi];
        }
        Ok(Law::Acceleration {
            gains: &self.gains,
            velocity_error: self.velocity_error.as_slice(),
            feed_forward: self.acceleration_ref.as_slice(),
        })
    }
}
