//! Joint velocity limits as bounds.

use std::any::Any;

use nalgebra::DVector;

use crate::constraints::{ConstraintKernel, ConstraintRows};
use crate::error::WbcError;
use crate::model::{Data, Model};
use crate::tasks::velocity::joint_v_indices;

/// `−v_max ≤ qdot ≤ v_max` on every movable joint (infinite where the URDF gives no limit;
/// the floating base is unbounded).
pub struct VelocityLimits {
    nv: usize,
    v_index: Vec<usize>,
    v_max: DVector<f64>,
}

impl VelocityLimits {
    /// The URDF velocity limits of `model`.
    pub fn new(model: &Model) -> Self {
        Self {
            nv: model.nv(),
            v_index: joint_v_indices(model),
            v_max: model.v_max().clone(),
        }
    }

    /// Replace the limits (one per movable joint, each `≥ 0`, `+inf` for none).
    pub fn set_limits(&mut self, v_max: &[f64]) -> Result<(), WbcError> {
        if v_max.len() != self.v_index.len() {
            return Err(WbcError::Dimension {
                what: "VelocityLimits limits".into(),
                got: v_max.len().to_string(),
                expected: format!("{} (movable joints)", self.v_index.len()),
            });
        }
        if let Some(j) = v_max.iter().position(|v| v.is_nan() || *v < 0.0) {
            return Err(WbcError::InvalidArgument(format!(
                "VelocityLimits: limit {} of joint {j} must be >= 0",
                v_max[j]
            )));
        }
        self.v_max.copy_from_slice(v_max);
        Ok(())
    }

    /// Multiply every limit by `factor` (`> 0`, e.g. 0.8 for a margin).
    pub fn scale_limits(&mut self, factor: f64) -> Result<(), WbcError> {
        crate::tasks::velocity::check_positive("VelocityLimits scale", factor)?;
        self.v_max *= factor;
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
        _data: &mut Data,
        rows: ConstraintRows<'_>,
    ) -> Result<(), WbcError> {
        rows.l.fill(f64::NEG_INFINITY);
        rows.u.fill(f64::INFINITY);
        for (j, &vi) in self.v_index.iter().enumerate() {
            rows.l[vi] = -self.v_max[j];
            rows.u[vi] = self.v_max[j];
        }
        Ok(())
    }

    fn as_any_mut(&mut self) -> &mut dyn Any {
        self
    }
}
