//! Centroidal angular-momentum task at acceleration level.

use std::any::Any;

use nalgebra::{DMatrix, Vector3};

use super::gains::Gains;
use crate::error::WbcError;
use crate::model::{centroidal_momentum_jdot_v, centroidal_momentum_matrix, Data, Model};
use crate::tasks::{TaskKernel, TaskRows};
use crate::variables::check_finite;

/// Default damping `Kd` of the angular-momentum error (`s⁻¹`).
pub const DEFAULT_MOMENTUM_KD: f64 = 10.0;

/// `A_G,ang qddot ≈ L̇_ref + Kd (L_ref − L) − Ȧ_G,ang v` (3 rows, world axes): the rate of the
/// centroidal angular momentum `L = A_G,ang v` (about the CoM; Orin, Goswami, Lee 2013).
///
/// The momentum is a velocity-level quantity, so its error is fed back through the damping
/// `Kd` of [`Gains`] only (`Kd = 10 s⁻¹` by default; `Kp` and `lambda` are not used):
/// `A qddot = b` makes `L̇ − L̇_ref = Kd (L_ref − L)`. A new task tracks zero momentum.
pub struct AngularMomentum {
    nv: usize,
    gains: Gains,
    reference: Vector3<f64>,
    rate_ref: Vector3<f64>,
    momentum: Vector3<f64>,
    cmm: DMatrix<f64>,
}

impl AngularMomentum {
    /// Task towards zero angular momentum.
    pub fn new(model: &Model) -> Result<Self, WbcError> {
        let mut gains = Gains::new(3, 0.0)?;
        gains.set_kd(DEFAULT_MOMENTUM_KD)?;
        Ok(Self {
            nv: model.nv(),
            gains,
            reference: Vector3::zeros(),
            rate_ref: Vector3::zeros(),
            momentum: Vector3::zeros(),
            cmm: DMatrix::zeros(6, model.nv()),
        })
    }

    /// Set the reference angular momentum and its rate (world axes, about the CoM).
    pub fn set_reference(
        &mut self,
        momentum: &Vector3<f64>,
        rate: &Vector3<f64>,
    ) -> Result<(), WbcError> {
        check_finite("AngularMomentum reference", momentum.as_slice())?;
        check_finite("AngularMomentum reference rate", rate.as_slice())?;
        self.reference = *momentum;
        self.rate_ref = *rate;
        Ok(())
    }

    /// The reference angular momentum.
    pub fn reference(&self) -> &Vector3<f64> {
        &self.reference
    }

    /// The angular momentum at the last update.
    pub fn actual_momentum(&self) -> &Vector3<f64> {
        &self.momentum
    }

    /// The gains (only `Kd` is used).
    pub fn gains(&self) -> &Gains {
        &self.gains
    }

    /// The gains, to set `Kd`.
    pub fn gains_mut(&mut self) -> &mut Gains {
        &mut self.gains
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
        self.momentum = rows.a.fixed_rows::<3>(0) * data.v();
        let drift = centroidal_momentum_jdot_v(model, data);
        let error = self.reference - self.momentum;
        for r in 0..3 {
            rows.b[r] = self.rate_ref[r] - drift[3 + r];
        }
        self.gains
            .add_feedback(0.0, &[0.0; 3], error.as_slice(), rows.b.as_mut_slice());
        Ok(())
    }

    fn as_any_mut(&mut self) -> &mut dyn Any {
        self
    }
}
