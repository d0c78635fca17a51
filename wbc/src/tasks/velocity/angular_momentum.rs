//! Angular-momentum task: the centroidal angular momentum towards a reference.

use nalgebra::{DMatrix, DVector, Vector3};

use crate::checks::check_finite;
use crate::error::WbcError;
use crate::model::{centroidal_momentum_matrix, Data, Model};
use crate::tasks::{Law, TaskKernel};

/// `A_G,ang qdot ≈ L_ref`: the angular rows of the centroidal momentum matrix (angular
/// momentum about the CoM, world axes) and the reference angular momentum (default zero).
///
/// The angular momentum is linear in `qdot`, so there is no error to feed back and `lambda`
/// is not used, as in OpenSoT.
pub struct AngularMomentum {
    nv: usize,
    reference: Vector3<f64>,
    cmm: DMatrix<f64>,
}

impl AngularMomentum {
    /// Task towards zero angular momentum.
    pub fn new(model: &Model) -> Self {
        Self {
            nv: model.nv(),
            reference: Vector3::zeros(),
            cmm: DMatrix::zeros(6, model.nv()),
        }
    }

    /// Set the reference angular momentum (world axes, about the CoM).
    pub fn set_reference(&mut self, momentum: &Vector3<f64>) -> Result<(), WbcError> {
        check_finite("AngularMomentum reference", momentum.as_slice())?;
        self.reference = *momentum;
        Ok(())
    }

    /// The reference angular momentum.
    pub fn reference(&self) -> &Vector3<f64> {
        &self.reference
    }

    /// The centroidal momentum matrix `A_G` (`[linear; angular]` rows) at the last update.
    pub(crate) fn momentum_matrix(&self) -> &DMatrix<f64> {
        &self.cmm
    }
}

impl TaskKernel for AngularMomentum {
    fn kind(&self) -> &'static str {
        "AngularMomentum"
    }

    fn rows(&self) -> usize {
        3
    }

    fn variable_size(&self) -> usize {
        self.nv
    }

    fn compute_error(
        &mut self,
        _model: &Model,
        _data: &mut Data,
        error: &mut DVector<f64>,
    ) -> Result<(), WbcError> {
        error.fill(0.0);
        Ok(())
    }

    fn compute_jacobian(
        &mut self,
        model: &Model,
        data: &mut Data,
        jacobian: &mut DMatrix<f64>,
    ) -> Result<(), WbcError> {
        centroidal_momentum_matrix(model, data, &mut self.cmm);
        jacobian.copy_from(&self.cmm.rows(3, 3));
        Ok(())
    }

    fn law(&mut self, _model: &Model, _data: &mut Data) -> Result<Law<'_>, WbcError> {
        Ok(Law::Velocity {
            feed_forward: Some(self.reference.as_slice()),
        })
    }
}
