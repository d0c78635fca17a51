//! Postural task: the movable joints towards a reference configuration.

use std::any::Any;

use nalgebra::DVector;

use super::{check_vector, joint_v_indices};
use crate::error::WbcError;
use crate::model::{Data, Model};
use crate::tasks::{TaskKernel, TaskRows};

/// `qdot_j ≈ lambda (q_ref,j − q_j) + qdot_ref,j` for every movable joint `j`.
///
/// One row per movable joint (on a floating base the base is left free: `A` selects the
/// joints' velocity indices, so `A = I` on a fixed base). Continuous joints use the plain
/// difference `q_ref − q` (MuJoCo hinges are unbounded angles). A new task holds the joint
/// positions of `data`.
pub struct Postural {
    nq: usize,
    nv: usize,
    q_index: Vec<usize>,
    v_index: Vec<usize>,
    reference: DVector<f64>,
    velocity_ref: DVector<f64>,
    error: DVector<f64>,
}

impl Postural {
    /// Task on every movable joint, holding the joint positions of `data`.
    pub fn new(model: &Model, data: &Data) -> Self {
        let nj = model.joint_names().len();
        let q_index: Vec<usize> = (0..nj).map(|j| model.joint_q_index(j)).collect();
        let reference = DVector::from_iterator(nj, q_index.iter().map(|&i| data.q()[i]));
        Self {
            nq: model.nq(),
            nv: model.nv(),
            v_index: joint_v_indices(model),
            q_index,
            reference,
            velocity_ref: DVector::zeros(nj),
            error: DVector::zeros(nj),
        }
    }

    /// Set the reference: either the movable joints' positions (one per joint, in
    /// `joint_names` order) or a whole configuration `q` (size `nq`, whose base part is
    /// ignored). The feed-forward velocity is reset to zero.
    pub fn set_reference(&mut self, q_ref: &[f64]) -> Result<(), WbcError> {
        let zeros = vec![0.0; self.reference.len()];
        self.set_reference_with_velocity(q_ref, &zeros)
    }

    /// Set the reference and the feed-forward joint velocities (one per movable joint).
    pub fn set_reference_with_velocity(
        &mut self,
        q_ref: &[f64],
        qdot_ref: &[f64],
    ) -> Result<(), WbcError> {
        let nj = self.reference.len();
        let joints = self.joint_part(q_ref)?;
        check_vector("Postural reference", joints, nj)?;
        check_vector("Postural reference velocity", qdot_ref, nj)?;
        self.reference.copy_from_slice(joints);
        self.velocity_ref.copy_from_slice(qdot_ref);
        Ok(())
    }

    /// The joint part of a reference given as joints only or as a whole configuration.
    fn joint_part<'a>(&self, q_ref: &'a [f64]) -> Result<&'a [f64], WbcError> {
        let nj = self.reference.len();
        let nq = self.nq;
        match q_ref.len() {
            n if n == nj => Ok(q_ref),
            n if n == nq => Ok(&q_ref[nq - nj..]),
            n => Err(WbcError::Dimension {
                what: "Postural reference".into(),
                got: n.to_string(),
                expected: format!("{nj} (movable joints) or {nq} (nq)"),
            }),
        }
    }

    /// The reference joint positions.
    pub fn reference(&self) -> &DVector<f64> {
        &self.reference
    }

    /// `q_ref − q` on the movable joints at the last update.
    pub fn error(&self) -> &DVector<f64> {
        &self.error
    }
}

impl TaskKernel for Postural {
    fn kind(&self) -> &'static str {
        "Postural"
    }

    fn rows(&self) -> usize {
        self.reference.len()
    }

    fn variable_size(&self) -> usize {
        self.nv
    }

    fn compute(
        &mut self,
        _model: &Model,
        data: &mut Data,
        lambda: f64,
        rows: TaskRows<'_>,
    ) -> Result<(), WbcError> {
        rows.a.fill(0.0);
        for (row, (&qi, &vi)) in self.q_index.iter().zip(&self.v_index).enumerate() {
            rows.a[(row, vi)] = 1.0;
            self.error[row] = self.reference[row] - data.q()[qi];
            rows.b[row] = lambda * self.error[row] + self.velocity_ref[row];
        }
        Ok(())
    }

    fn as_any_mut(&mut self) -> &mut dyn Any {
        self
    }
}
