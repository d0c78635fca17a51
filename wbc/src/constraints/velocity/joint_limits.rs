//! Joint position limits as bounds on the joint velocities.

use std::any::Any;

use nalgebra::DVector;

use crate::constraints::{ConstraintKernel, ConstraintRows};
use crate::error::WbcError;
use crate::model::{Data, Model};
use crate::tasks::velocity::{check_positive, joint_v_indices};

/// `gain (q_min − q) / dt ≤ qdot ≤ gain (q_max − q) / dt` on every movable joint.
///
/// With `gain = 1` one step `q + dt qdot` of the largest allowed velocity lands exactly on the
/// limit; a gain `< 1` lets the joint approach its limit geometrically (each step covers that
/// fraction of the remaining distance), which is gentler when the integration is not exactly
/// `q + dt qdot`. Unlimited (continuous) joints have infinite bounds; the floating base is
/// unbounded. A joint already beyond a limit gets a bound that brings it back.
pub struct JointLimits {
    nv: usize,
    q_index: Vec<usize>,
    v_index: Vec<usize>,
    q_min: DVector<f64>,
    q_max: DVector<f64>,
    dt: f64,
    gain: f64,
}

impl JointLimits {
    /// The URDF limits of `model`, control period `dt` (`> 0`), gain 1.
    pub fn new(model: &Model, dt: f64) -> Result<Self, WbcError> {
        check_positive("JointLimits dt", dt)?;
        let nj = model.joint_names().len();
        Ok(Self {
            nv: model.nv(),
            q_index: (0..nj).map(|j| model.joint_q_index(j)).collect(),
            v_index: joint_v_indices(model),
            q_min: model.q_min().clone(),
            q_max: model.q_max().clone(),
            dt,
            gain: 1.0,
        })
    }

    /// Replace the limits (one per movable joint, `q_min ≤ q_max`, no NaN; ±inf for none),
    /// e.g. to keep a margin inside the URDF limits.
    pub fn set_limits(&mut self, q_min: &[f64], q_max: &[f64]) -> Result<(), WbcError> {
        check_limits("JointLimits", q_min, q_max, self.q_index.len())?;
        self.q_min.copy_from_slice(q_min);
        self.q_max.copy_from_slice(q_max);
        Ok(())
    }

    /// Set the gain (`0 < gain ≤ 1`).
    pub fn set_gain(&mut self, gain: f64) -> Result<(), WbcError> {
        if !(gain > 0.0 && gain <= 1.0) {
            return Err(WbcError::InvalidArgument(format!(
                "JointLimits gain must be in (0, 1], got {gain}"
            )));
        }
        self.gain = gain;
        Ok(())
    }

    /// Set the control period `dt` (`> 0`).
    pub fn set_dt(&mut self, dt: f64) -> Result<(), WbcError> {
        check_positive("JointLimits dt", dt)?;
        self.dt = dt;
        Ok(())
    }

    /// The lower limits.
    pub fn q_min(&self) -> &DVector<f64> {
        &self.q_min
    }

    /// The upper limits.
    pub fn q_max(&self) -> &DVector<f64> {
        &self.q_max
    }
}

/// Error unless `lo`, `hi` have `n` entries, no NaN and `lo ≤ hi`.
pub(crate) fn check_limits(what: &str, lo: &[f64], hi: &[f64], n: usize) -> Result<(), WbcError> {
    for (name, v) in [("lower", lo), ("upper", hi)] {
        if v.len() != n {
            return Err(WbcError::Dimension {
                what: format!("{what} {name} limits"),
                got: v.len().to_string(),
                expected: format!("{n} (movable joints)"),
            });
        }
        if let Some(index) = v.iter().position(|x| x.is_nan()) {
            return Err(WbcError::NotFinite {
                what: format!("{what} {name} limits"),
                index,
                value: f64::NAN,
            });
        }
    }
    if let Some(j) = (0..n).find(|&j| lo[j] > hi[j]) {
        return Err(WbcError::InvalidArgument(format!(
            "{what}: lower limit {} > upper limit {} at joint {j}",
            lo[j], hi[j]
        )));
    }
    Ok(())
}

impl ConstraintKernel for JointLimits {
    fn kind(&self) -> &'static str {
        "JointLimits"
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
        let scale = self.gain / self.dt;
        for (j, (&qi, &vi)) in self.q_index.iter().zip(&self.v_index).enumerate() {
            let q = data.q()[qi];
            rows.l[vi] = scale * (self.q_min[j] - q);
            rows.u[vi] = scale * (self.q_max[j] - q);
        }
        Ok(())
    }

    fn as_any_mut(&mut self) -> &mut dyn Any {
        self
    }
}
