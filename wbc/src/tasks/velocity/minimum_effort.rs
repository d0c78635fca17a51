//! Minimum-effort task: move the joints down the gradient of the gravity-torque effort.

use nalgebra::{DMatrix, DVector};

use super::gradient::{JointGradient, DEFAULT_STEP};
use super::select_joints;
use crate::error::WbcError;
use crate::model::{gravity_forces, Data, Model};
use crate::tasks::{Law, TaskKernel};

/// `qdot_j ≈ −lambda ∂E/∂q_j` for every movable joint, with the effort
/// `E(q) = Σ_j (g_j(q) / τmax_j)²` of the gravity torques `g(q)` (OpenSoT's MinimumEffort).
///
/// Joints without an effort limit (infinite in the URDF) are weighted 1. The gradient is taken
/// by central differences of the model ([`JointGradient`]): `2 nj` gravity evaluations per
/// update, on a workspace of the task's own. One row per movable joint (`A = I` on a fixed
/// base); on a floating base the base is left free and the effort is that of the joints at the
/// current base orientation.
pub struct MinimumEffort {
    nv: usize,
    v_index: Vec<usize>,
    weights: DVector<f64>,
    gradient: JointGradient,
    grad: DVector<f64>,
    effort: f64,
}

impl MinimumEffort {
    /// Task on every movable joint, differences of step [`DEFAULT_STEP`].
    pub fn new(model: &Model) -> Result<Self, WbcError> {
        let weights = model.effort_max().map(|t| {
            if t.is_finite() && t > 0.0 {
                1.0 / (t * t)
            } else {
                1.0
            }
        });
        Ok(Self {
            nv: model.nv(),
            v_index: model.joint_v_indices(),
            weights,
            gradient: JointGradient::new(model, DEFAULT_STEP)?,
            grad: DVector::zeros(model.nv()),
            effort: 0.0,
        })
    }

    /// The effort `E(q)` at the state of `data` (which is not otherwise changed).
    pub fn effort(&self, model: &Model, data: &mut Data) -> f64 {
        effort(model, data, &self.weights, &self.v_index)
    }

    /// `E` at the last update.
    pub fn last_effort(&self) -> f64 {
        self.effort
    }

    /// `∂E/∂qdot`-indexed gradient (size `nv`, zero on the base) at the last update.
    pub fn gradient(&self) -> &DVector<f64> {
        &self.grad
    }
}

/// `Σ_j w_j g_j²` over the movable joints.
fn effort(model: &Model, data: &mut Data, weights: &DVector<f64>, v_index: &[usize]) -> f64 {
    let g = gravity_forces(model, data);
    v_index
        .iter()
        .zip(weights.iter())
        .map(|(&vi, w)| w * g[vi] * g[vi])
        .sum()
}

impl TaskKernel for MinimumEffort {
    fn kind(&self) -> &'static str {
        "MinimumEffort"
    }

    fn rows(&self) -> usize {
        self.v_index.len()
    }

    fn variable_size(&self) -> usize {
        self.nv
    }

    fn compute_error(
        &mut self,
        model: &Model,
        data: &mut Data,
        error: &mut DVector<f64>,
    ) -> Result<(), WbcError> {
        let (weights, v_index) = (&self.weights, &self.v_index);
        self.effort = effort(model, data, weights, v_index);
        self.gradient.compute(
            model,
            data.q(),
            |m, d| effort(m, d, weights, v_index),
            &mut self.grad,
        )?;
        for (row, &vi) in v_index.iter().enumerate() {
            error[row] = -self.grad[vi];
        }
        Ok(())
    }

    fn compute_jacobian(
        &mut self,
        _model: &Model,
        _data: &mut Data,
        jacobian: &mut DMatrix<f64>,
    ) -> Result<(), WbcError> {
        select_joints(&self.v_index, jacobian);
        Ok(())
    }

    fn law(&mut self, _model: &Model, _data: &mut Data) -> Result<Law<'_>, WbcError> {
        Ok(Law::Velocity { feed_forward: None })
    }
}
