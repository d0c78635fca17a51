//! Joint velocity limits as bounds.

use nalgebra::DVector;

use crate::checks::{check_non_negative, check_positive};
use crate::constraints::joint_bounds::{BoundRule, JointBounds};
use crate::error::WbcError;
use crate::model::Model;

/// `−v_max ≤ qdot ≤ v_max` on every movable joint (infinite where the URDF gives no limit;
/// the floating base is unbounded).
pub type VelocityLimits = JointBounds<SpeedLimit>;

/// The rule of [`VelocityLimits`]: the joint speed limits themselves.
pub struct SpeedLimit {
    v_max: DVector<f64>,
}

impl BoundRule for SpeedLimit {
    const KIND: &'static str = "VelocityLimits";

    fn bounds(&self, j: usize, _q: f64, _v: f64) -> (f64, f64) {
        (-self.v_max[j], self.v_max[j])
    }
}

impl JointBounds<SpeedLimit> {
    /// The URDF velocity limits of `model`.
    pub fn new(model: &Model) -> Self {
        let rule = SpeedLimit {
            v_max: model.v_max().clone(),
        };
        Self::with_rule(model, rule)
    }

    /// Replace the limits (one per movable joint, each `≥ 0`, `+inf` for none).
    pub fn set_limits(&mut self, v_max: &[f64]) -> Result<(), WbcError> {
        check_non_negative("VelocityLimits limits", v_max, self.joint_count())?;
        self.rule.v_max.copy_from_slice(v_max);
        Ok(())
    }

    /// Multiply every limit by `factor` (`> 0`, e.g. 0.8 for a margin).
    pub fn scale_limits(&mut self, factor: f64) -> Result<(), WbcError> {
        check_positive("VelocityLimits scale", factor)?;
        self.rule.v_max *= factor;
        Ok(())
    }

    /// The limits.
    pub fn v_max(&self) -> &DVector<f64> {
        &self.rule.v_max
    }
}
