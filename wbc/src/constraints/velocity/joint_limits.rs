//! Joint position limits as bounds on the joint velocities.

use nalgebra::DVector;

use crate::checks::{check_limits, check_positive};
use crate::constraints::joint_bounds::{BoundRule, JointBounds};
use crate::error::WbcError;
use crate::model::Model;

/// `gain (q_min − q) / dt ≤ qdot ≤ gain (q_max − q) / dt` on every movable joint.
///
/// With `gain = 1` one step `q + dt qdot` of the largest allowed velocity lands exactly on the
/// limit; a gain `< 1` lets the joint approach its limit geometrically (each step covers that
/// fraction of the remaining distance), which is gentler when the integration is not exactly
/// `q + dt qdot`. Unlimited (continuous) joints have infinite bounds; the floating base is
/// unbounded. A joint already beyond a limit gets a bound that brings it back.
pub type JointLimits = JointBounds<PositionStep>;

/// The rule of [`JointLimits`]: the velocity that covers `gain` of the gap to each position
/// limit in one step `dt`.
pub struct PositionStep {
    q_min: DVector<f64>,
    q_max: DVector<f64>,
    dt: f64,
    gain: f64,
}

impl BoundRule for PositionStep {
    const KIND: &'static str = "JointLimits";

    fn bounds(&self, j: usize, q: f64, _v: f64) -> (f64, f64) {
        let scale = self.gain / self.dt;
        (scale * (self.q_min[j] - q), scale * (self.q_max[j] - q))
    }
}

impl JointBounds<PositionStep> {
    /// The URDF limits of `model`, control period `dt` (`> 0`), gain 1.
    pub fn new(model: &Model, dt: f64) -> Result<Self, WbcError> {
        check_positive("JointLimits dt", dt)?;
        let rule = PositionStep {
            q_min: model.q_min().clone(),
            q_max: model.q_max().clone(),
            dt,
            gain: 1.0,
        };
        Ok(Self::with_rule(model, rule))
    }

    /// Replace the limits (one per movable joint, `q_min ≤ q_max`, no NaN; ±inf for none),
    /// e.g. to keep a margin inside the URDF limits.
    pub fn set_limits(&mut self, q_min: &[f64], q_max: &[f64]) -> Result<(), WbcError> {
        check_limits("JointLimits", q_min, q_max, self.joint_count())?;
        self.rule.q_min.copy_from_slice(q_min);
        self.rule.q_max.copy_from_slice(q_max);
        Ok(())
    }

    /// Set the gain (`0 < gain ≤ 1`).
    pub fn set_gain(&mut self, gain: f64) -> Result<(), WbcError> {
        if !(gain > 0.0 && gain <= 1.0) {
            return Err(WbcError::InvalidParameter {
                what: "JointLimits gain".into(),
                value: gain,
                requirement: "in (0, 1]",
            });
        }
        self.rule.gain = gain;
        Ok(())
    }

    /// Set the control period `dt` (`> 0`).
    pub fn set_dt(&mut self, dt: f64) -> Result<(), WbcError> {
        check_positive("JointLimits dt", dt)?;
        self.rule.dt = dt;
        Ok(())
    }

    /// The lower limits.
    pub fn q_min(&self) -> &DVector<f64> {
        &self.rule.q_min
    }

    /// The upper limits.
    pub fn q_max(&self) -> &DVector<f64> {
        &self.rule.q_max
    }
}
