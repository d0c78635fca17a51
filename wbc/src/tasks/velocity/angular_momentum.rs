//! Angular-momentum task: the centroidal angular momentum towards a reference.

use std::any::Any;

use nalgebra::{DMatrix, Vector3};

use crate::error::WbcError;
use crate::model::{centroidal_momentum_matrix, Data, Model};
use crate::tasks::{TaskKernel, TaskRows};
use crate::variables::check_finite;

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

    fn compute(
        &mut self,
        model: &Model,
        data: &mut Data,
        _lambda: f64,
        rows: TaskRows<'_>,
    ) -> Result<(), WbcError> {
        centroidal_momentum_matrix(model, data, &mut self.cmm);
        rows.a.copy_from(&self.cmm.rows(3, 3));
        rows.b.copy_from(&self.reference);
        Ok(())
    }

    fn as_any_mut(&mut self) -> &mut dyn Any {
        self
    }
}
