//! Postural task: the movable joints towards a reference configuration.

use nalgebra::{DMatrix, DVector};

use super::select_joints;
use crate::checks::check_vector;
use crate::error::WbcError;
use crate::model::{Data, Model};
use crate::tasks::{Law, TaskKernel};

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
        let q_index: Vec<usize> = model.joint_q_indices();
        let reference = DVector::from_iterator(nj, q_index.iter().map(|&i| data.q()[i]));
        Self {
            nq: model.nq(),
            nv: model.nv(),
            v_index: model.joint_v_indices(),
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
        let joints = self.checked_reference(q_ref, qdot_ref)?;
        self.reference.copy_from_slice(joints);
        self.velocity_ref.copy_from_slice(qdot_ref);
        Ok(())
    }

    /// The joint part of `q_ref` once it and `qdot_ref` are checked (sizes, finiteness).
    pub(crate) fn checked_reference<'a>(
        &self,
        q_ref: &'a [f64],
        qdot_ref: &[f64],
    ) -> Result<&'a [f64], WbcError> {
        let nj = self.reference.len();
        let joints = self.joint_part(q_ref)?;
        check_vector("Postural reference", joints, nj)?;
        check_vector("Postural reference velocity", qdot_ref, nj)?;
        Ok(joints)
    }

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

    /// The reference joint velocities (the feed-forward).
    pub fn reference_velocity(&self) -> &DVector<f64> {
        &self.velocity_ref
    }

    /// Velocity index of each movable joint (the rows' columns).
    pub(crate) fn v_index(&self) -> &[usize] {
        &self.v_index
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

    fn compute_error(
        &mut self,
        _model: &Model,
        data: &mut Data,
        error: &mut DVector<f64>,
    ) -> Result<(), WbcError> {
        for (row, &qi) in self.q_index.iter().enumerate() {
            self.error[row] = self.reference[row] - data.q()[qi];
        }
        error.copy_from(&self.error);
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
        Ok(Law::Velocity {
            feed_forward: Some(self.velocity_ref.as_slice()),
        })
    }
}
