//! Joint velocity limits at acceleration level: bounds on the next step's velocity.

use nalgebra::DVector;

use crate::checks::{check_non_negative, check_positive};
use crate::constraints::joint_bounds::{BoundRule, JointBounds};
use crate::error::WbcError;
use crate::model::Model;

/// `−v_max ≤ v + dt·qddot ≤ v_max` on every movable joint: the velocity after one step of
/// MuJoCo's integrator (`v⁺ = v + dt·qddot`) is within the limits.
///
/// The bounds `((−v_max − v) / dt, (v_max − v) / dt)` never cross (`u − l = 2 v_max / dt`),
/// and a joint above its limit is brought back in one step. Infinite where the URDF gives no
/// limit; the floating base is unbounded. [`JointLimits`](super::JointLimits) includes the
/// same condition; this constraint is for stacks without position limits.
pub type VelocityLimits = JointBounds<NextVelocity>;

/// The rule of [`VelocityLimits`]: the accelerations that keep `v + dt·qddot` within
/// `±v_max`.
pub struct NextVelocity {
    v_max: DVector<f64>,
    dt: f64,
}

impl BoundRule for NextVelocity {
    const KIND: &'static str = "VelocityLimits";

    fn bounds(&self, j: usize, _q: f64, v: f64) -> (f64, f64) {
        (
            (-self.v_max[j] - v) / self.dt,
            (self.v_max[j] - v) / self.dt,
        )
    }
}

impl JointBounds<NextVelocity> {
    /// The URDF velocity limits of `model`, control period `dt` (`> 0`).
    pub fn new(model: &Model, dt: f64) -> Result<Self, WbcError> {
        check_positive("VelocityLimits dt", dt)?;
        let rule = NextVelocity {
            v_max: model.v_max().clone(),
            dt,
        };
        Ok(Self::with_rule(model, rule))
    }

    /// Replace the limits (one per movable joint, each `≥ 0`, `+inf` for none).
    pub fn set_limits(&mut self, v_max: &[f64]) -> Result<(), WbcError> {
        check_non_negative("VelocityLimits limits", v_max, self.joint_count())?;
        self.rule.v_max.copy_from_slice(v_max);
        Ok(())
    }

    /// Set the control period `dt` (`> 0`).
    pub fn set_dt(&mut self, dt: f64) -> Result<(), WbcError> {
        check_positive("VelocityLimits dt", dt)?;
        self.rule.dt = dt;
        Ok(())
    }

    /// The limits.
    pub fn v_max(&self) -> &DVector<f64> {
        &self.rule.v_max
    }
}
