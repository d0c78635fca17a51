//! Centre-of-mass task.

use nalgebra::{DMatrix, DVector, Vector3};

use crate::checks::check_finite;
use crate::error::WbcError;
use crate::model::{center_of_mass, com_jacobian, Data, Model};
use crate::tasks::{Law, TaskKernel};

/// `J_com qdot ≈ lambda (c_ref − c) + ċ_ref` (3 rows, world axes).
///
/// The CoM is that of every body, the root included (MuJoCo's `subtree_com[0]`). A new task
/// holds the CoM of `data`.
pub struct CoM {
    nv: usize,
    reference: Vector3<f64>,
    velocity_ref: Vector3<f64>,
    com: Vector3<f64>,
    jacobian: DMatrix<f64>,
}

impl CoM {
    /// Task holding the CoM of `data`.
    pub fn new(model: &Model, data: &Data) -> Self {
        Self {
            nv: model.nv(),
            reference: center_of_mass(model, data),
            velocity_ref: Vector3::zeros(),
            com: center_of_mass(model, data),
            jacobian: DMatrix::zeros(3, model.nv()),
        }
    }

    /// Set the reference position (world); the feed-forward velocity is reset to zero.
    pub fn set_reference(&mut self, com: &Vector3<f64>) -> Result<(), WbcError> {
        self.set_reference_with_velocity(com, &Vector3::zeros())
    }

    /// Set the reference position and the feed-forward velocity (world).
    pub fn set_reference_with_velocity(
        &mut self,
        com: &Vector3<f64>,
        velocity: &Vector3<f64>,
    ) -> Result<(), WbcError> {
        check_finite("CoM reference", com.as_slice())?;
        check_finite("CoM reference velocity", velocity.as_slice())?;
        self.reference = *com;
        self.velocity_ref = *velocity;
        Ok(())
    }

    /// The reference position.
    pub fn reference(&self) -> &Vector3<f64> {
        &self.reference
    }

    /// The CoM at the last update.
    pub fn actual_position(&self) -> &Vector3<f64> {
        &self.com
    }

    /// `c_ref − c` at the last update.
    pub fn error(&self) -> Vector3<f64> {
        self.reference - self.com
    }

    /// The reference velocity (the feed-forward).
    pub fn reference_velocity(&self) -> &Vector3<f64> {
        &self.velocity_ref
    }

    /// The CoM Jacobian `J_c` at the last update.
    pub(crate) fn jacobian(&self) -> &DMatrix<f64> {
        &self.jacobian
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
        self.nv
    }

    fn compute_error(
        &mut self,
        model: &Model,
        data: &mut Data,
        error: &mut DVector<f64>,
    ) -> Result<(), WbcError> {
        self.com = center_of_mass(model, data);
        error.copy_from(&(self.reference - self.com));
        Ok(())
    }

    fn compute_jacobian(
        &mut self,
        model: &Model,
        data: &mut Data,
        jacobian: &mut DMatrix<f64>,
    ) -> Result<(), WbcError> {
        com_jacobian(model, data, &mut self.jacobian);
        jacobian.copy_from(&self.jacobian);
        Ok(())
    }

    fn law(&mut self, _model: &Model, _data: &mut Data) -> Result<Law<'_>, WbcError> {
        Ok(Law::Velocity {
            feed_forward: Some(self.velocity_ref.as_slice()),
        })
    }
}
