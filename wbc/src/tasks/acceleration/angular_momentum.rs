//! Centroidal angular-momentum task at acceleration level.

use nalgebra::Vector3;

use super::gains::Gains;
use crate::checks::check_finite;
use crate::error::WbcError;
use crate::model::{centroidal_momentum_jdot_v, Data, Model};
use crate::tasks::{velocity, Law, TaskKernel};

/// Default damping `Kd` of the angular-momentum error (`s⁻¹`).
pub const DEFAULT_MOMENTUM_KD: f64 = 10.0;

/// `A_G,ang qddot ≈ L̇_ref + Kd (L_ref − L) − Ȧ_G,ang v` (3 rows, world axes): the rate of the
/// centroidal angular momentum `L = A_G,ang v` (about the CoM; Orin, Goswami, Lee 2013).
///
/// The momentum is a velocity-level quantity, so its error is fed back through the damping
/// `Kd` of [`Gains`] only (`Kd = 10 s⁻¹` by default; `Kp` and `lambda` are not used):
/// `A qddot = b` makes `L̇ − L̇_ref = Kd (L_ref − L)`. A new task tracks zero momentum.
pub struct AngularMomentum {
    /// The velocity-level task: reference momentum and rows.
    momentum_task: velocity::AngularMomentum,
    gains: Gains,
    rate_ref: Vector3<f64>,
    momentum: Vector3<f64>,
    velocity_error: Vector3<f64>,
    feed_forward: Vector3<f64>,
}

impl AngularMomentum {
    /// Task towards zero angular momentum.
    pub fn new(model: &Model) -> Result<Self, WbcError> {
        let mut gains = Gains::new(3, 0.0)?;
        gains.set_kd(DEFAULT_MOMENTUM_KD)?;
        Ok(Self {
            momentum_task: velocity::AngularMomentum::new(model),
            gains,
            rate_ref: Vector3::zeros(),
            momentum: Vector3::zeros(),
            velocity_error: Vector3::zeros(),
            feed_forward: Vector3::zeros(),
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
        self.momentum_task.set_reference(momentum)?;
        self.rate_ref = *rate;
        Ok(())
    }

    /// The reference angular momentum.
    pub fn reference(&self) -> &Vector3<f64> {
        self.momentum_task.reference()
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
        self.momentum_task.variable_size()
    }

    kinematics_of!(momentum_task);

    fn law(&mut self, model: &Model, data: &mut Data) -> Result<Law<'_>, WbcError> {
        self.momentum = self.momentum_task.momentum_matrix().fixed_rows::<3>(3) * data.v();
        let drift = centroidal_momentum_jdot_v(model, data);
        self.velocity_error = self.momentum_task.reference() - self.momentum;
        for r in 0..3 {
            self.feed_forward[r] = self.rate_ref[r] - drift[3 + r];
        }
        Ok(Law::Acceleration {
            gains: &self.gains,
            velocity_error: self.velocity_error.as_slice(),
            feed_forward: self.feed_forward.as_slice(),
        })
    }
}
