//! Contact task at acceleration level: a contact point (or surface) does not accelerate.

use nalgebra::{DMatrix, DVector, UnitQuaternion, Vector3, Vector6};

use super::gains::Gains;
use crate::contact::{ContactKind, ContactPoint};
use crate::error::WbcError;
use crate::model::{Data, Model};
use crate::tasks::velocity::orientation_error;
use crate::tasks::{Law, TaskKernel};

/// `J_c qddot ≈ −J̇_c v + Kd (0 − J_c v) + λ Kp e` on the rows of the contact (3 for a point
/// contact: the point's linear acceleration; 6 for a surface contact: `[linear; angular]`),
/// world axes.
///
/// With the default zero gains the rows are exactly `J_c qddot + J̇_c v = 0`: the contact
/// does not accelerate. `Kd` damps a residual contact velocity and `Kp` pulls the point (and
/// for a surface, the frame's orientation: the rotation vector of `R_ref Rᵀ`) back to where
/// the task was built or [`Contact::reset_reference`] put it; `λ` (the task's `lambda`)
/// scales `Kp`.
pub struct Contact {
    nv: usize,
    point: ContactPoint,
    gains: Gains,
    position_ref: Vector3<f64>,
    rotation_ref: UnitQuaternion<f64>,
    velocity: Vector6<f64>,
    error: Vector6<f64>,
    velocity_error: Vector6<f64>,
    feed_forward: Vector6<f64>,
}

impl Contact {
    /// Task on `point`, holding its pose in `data`; zero gains.
    pub fn new(model: &Model, data: &Data, point: ContactPoint) -> Result<Self, WbcError> {
        let mut task = Self {
            nv: model.nv(),
            point,
            gains: Gains::new(point.dim(), 0.0)?,
            position_ref: Vector3::zeros(),
            rotation_ref: UnitQuaternion::identity(),
            velocity: Vector6::zeros(),
            error: Vector6::zeros(),
            velocity_error: Vector6::zeros(),
            feed_forward: Vector6::zeros(),
        };
        task.reset_reference(data);
        Ok(task)
    }

    /// Hold the contact's current pose (the reference of the `Kp` term).
    pub fn reset_reference(&mut self, data: &Data) {
        self.position_ref = self.point.position(data);
        self.rotation_ref = self.point.orientation(data);
    }

    /// The contact.
    pub fn point(&self) -> &ContactPoint {
        &self.point
    }

    /// The reference position of the contact point.
    pub fn reference_position(&self) -> &Vector3<f64> {
        &self.position_ref
    }

    /// The contact's velocity `J_c v` (its rows) at the last update.
    pub fn velocity(&self) -> &[f64] {
        &self.velocity.as_slice()[..self.point.dim()]
    }

    /// The gains (zero by default).
    pub fn gains(&self) -> &Gains {
        &self.gains
    }

    /// The gains, to set `Kp` and `Kd`.
    pub fn gains_mut(&mut self) -> &mut Gains {
        &mut self.gains
    }
}

impl TaskKernel for Contact {
    fn kind(&self) -> &'static str {
        "Contact"
    }

    fn rows(&self) -> usize {
        self.point.dim()
    }

    fn variable_size(&self) -> usize {
        self.nv
    }

    fn compute_error(
        &mut self,
        _model: &Model,
        data: &mut Data,
        error: &mut DVector<f64>,
    ) -> Result<(), WbcError> {
        self.error.fill(0.0);
        let position_error = self.position_ref - self.point.position(data);
        self.error.fixed_rows_mut::<3>(0).copy_from(&position_error);
        if self.point.kind() == ContactKind::Surface {
            let actual = self.point.orientation(data);
            let e = orientation_error(&self.rotation_ref, &actual);
            self.error.fixed_rows_mut::<3>(3).copy_from(&e);
        }
        error.copy_from(&self.error.rows(0, self.point.dim()));
        Ok(())
    }

    fn compute_jacobian(
        &mut self,
        model: &Model,
        data: &mut Data,
        jacobian: &mut DMatrix<f64>,
    ) -> Result<(), WbcError> {
        let dim = self.point.dim();
        jacobian.copy_from(&self.point.jacobian(model, data).rows(0, dim));
        Ok(())
    }

    fn law(&mut self, model: &Model, data: &mut Data) -> Result<Law<'_>, WbcError> {
        self.velocity = self.point.velocity(model, data);
        let drift = self.point.jdot_v(model, data);
        for r in 0..self.point.dim() {
            self.feed_forward[r] = -drift[r];
            self.velocity_error[r] = -self.velocity[r];
        }
        let dim = self.point.dim();
        Ok(Law::Acceleration {
            gains: &self.gains,
            velocity_error: &self.velocity_error.as_slice()[..dim],
            feed_forward: &self.feed_forward.as_slice()[..dim],
        })
    }
}
