//! The one kernel behind every joint limit of every level: bounds `l_j ≤ y[v_j] ≤ u_j` on the
//! velocity index `v_j` of each movable joint `j`, computed by a [`BoundRule`] from the
//! joint's position and velocity. The floating base is unbounded.
//!
//! The rules are the users' constraints:
//! [`velocity::JointLimits`](crate::constraints::velocity::JointLimits),
//! [`velocity::VelocityLimits`](crate::constraints::velocity::VelocityLimits),
//! [`acceleration::JointLimits`](crate::constraints::acceleration::JointLimits) and
//! [`acceleration::VelocityLimits`](crate::constraints::acceleration::VelocityLimits) are
//! [`JointBounds`] of their rule.

use crate::constraints::{ConstraintKernel, ConstraintRows};
use crate::error::WbcError;
use crate::model::{Data, Model};

/// How the bounds of one joint follow from its state.
pub trait BoundRule: Send + 'static {
    /// The kind of the constraint (`"JointLimits"`, `"VelocityLimits"`).
    const KIND: &'static str;

    /// The bounds `(l, u)` of movable joint `j` at position `q` and velocity `v`.
    fn bounds(&self, j: usize, q: f64, v: f64) -> (f64, f64);
}

/// Bounds on the movable joints' entries of a variable of size `nv`, one [`BoundRule`] for
/// all of them.
pub struct JointBounds<R> {
    nv: usize,
    q_index: Vec<usize>,
    v_index: Vec<usize>,
    pub(crate) rule: R,
}

impl<R: BoundRule> JointBounds<R> {
    /// The bounds of `rule` on the movable joints of `model`.
    pub(crate) fn with_rule(model: &Model, rule: R) -> Self {
        Self {
            nv: model.nv(),
            q_index: model.joint_q_indices(),
            v_index: model.joint_v_indices(),
            rule,
        }
    }

    /// The number of movable joints (the length of every per-joint limit).
    pub(crate) fn joint_count(&self) -> usize {
        self.q_index.len()
    }
}

impl<R: BoundRule> ConstraintKernel for JointBounds<R> {
    fn kind(&self) -> &'static str {
        R::KIND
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
        for (j, (&qi, &vi)) in self.q_index.iter().zip(&self.v_index).enumerate() {
            let (l, u) = self.rule.bounds(j, data.q()[qi], data.v()[vi]);
            rows.l[vi] = l;
            rows.u[vi] = u;
        }
        Ok(())
    }
}
