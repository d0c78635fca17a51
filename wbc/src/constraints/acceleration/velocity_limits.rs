//! Joint velocity limits at acceleration level: bounds on the next step's velocity.

use std::any::Any;

use nalgebra::DVector;

use super::joint_limits::check_non_negative;
use crate::constraints::{ConstraintKernel, ConstraintRows};
use crate::error::WbcError;
use crate::model::{Data, Model};
use crate::tasks::velocity::{check_positive, joint_v_indices};

/// `−v_max ≤ v + dt·qddot ≤ v_max` on every movable joint: the velocity after one step of
/// MuJoCo's integrator (`v⁺ = v + dt·qddot`) is within the limits.
///
/// The bounds `((−v_max − v) / dt, (v_max − v) / dt)` never cross (`u − l = 2 v_max / dt`),
/// and a joint above its limit is brought back in one step. Infinite where the URDF gives no
/// limit; the floating base is unbounded. [`JointLimits`](super::JointLimits) includes the
/// same condition; this constraint is for stacks without position limits.
pub struct VelocityLimits {
    nv: usize,
    v_index: Vec<usize>,
    v_max: DVector<f64>,
    dt: f64,
}

impl VelocityLimits {
    /// The URDF velocity limits of `model`, control period `dt` (`> 0`).
    pub fn new(model: &Model, dt: f64) -> Result<Self, WbcError> {
        check_positive("VelocityLimits dt", dt)?;
        Ok(Self {
            nv: model.nv(),
            v_index: joint_v_indices(model),
            v_max: model.v_max().clone(),
            dt,
        })
    }

    /// Replace the limits (one per movable joint, each `≥ 0`, `+inf` for none).
    pub fn set_limits(&mut self, v_max: &[f64]) -> Result<(), WbcError> {
        check_non_negative("VelocityLimits limits", v_max, self.v_index.len())?;
        self.v_max.copy_from_slice(v_max);
        Ok(())
    }

    /// Set the control period `dt` (`> 0`).
    pub fn set_dt(&mut self, dt: f64) -> Result<(), WbcError> {
        check_positive("VelocityLimits dt", dt)?;
        self.dt = dt;
        Ok(())
    }

    /// The limits.
    pub fn v_max(&self) -> &DVector<f64> {
        &self.v_max
    }
}

impl ConstraintKernel for VelocityLimits {
    fn kind(&self) -> &'static str {
        "VelocityLimits"
    }

    fn rows(&self) -> usize {
        self.nv
    }

    fn variable_size(&self) -> usize {
        self.nv
    }

    fn is_bound(&self) -> bool {
        true
    }

    fn compute(
        &mut self,
        _model: &Model,
        data: &mut Data,
        rows: ConstraintRows<'_>,
    ) -> Result<(), WbcError> {
        rows.l.fill(f64::NEG_INFINITY);
        rows.u.fill(f64::INFINITY);
        for (j, &vi) in self.v_index.iter().enumerate() {
            let v = data.v()[vi];
            rows.l[vi] = (-self.v_max[j] - v) / self.dt;
            rows.u[vi] = (self.v_max[j] - v) / self.dt;
        }
        Ok(())
    }

    fn as_any_mut(&mut self) -> &mut dyn Any {
        self
    }
}
