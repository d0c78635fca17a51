//! Postural task at acceleration level: the movable joints towards a reference trajectory.

use std::any::Any;

use nalgebra::DVector;

use super::gains::{Gains, DEFAULT_KP};
use crate::error::WbcError;
use crate::model::{Data, Model};
use crate::tasks::velocity::{check_vector, joint_v_indices};
use crate::tasks::{TaskKernel, TaskRows};

/// `qddot_j ≈ qdd_ref + Kd (qd_ref − qd) + λ Kp (q_ref − q)` on the movable joints.
///
/// One row per movable joint: `A` selects the joints' velocity indices (`A = I` on a fixed
/// base; on a floating base the base is left free). Continuous joints use the plain
/// difference `q_ref − q`. Gains: [`Gains`] on as many rows as joints (`Kp = 100`,
/// `Kd = 2 √Kp` until set); `λ` (the task's `lambda`) multiplies `Kp`. A new task holds the
/// joint positions of `data` with zero reference velocity and acceleration.
pub struct Postural {
    nq: usize,
    nv: usize,
    q_index: Vec<usize>,
    v_index: Vec<usize>,
    gains: Gains,
    reference: DVector<f64>,
    velocity_ref: DVector<f64>,
    acceleration_ref: DVector<f64>,
    error: DVector<f64>,
    velocity_error: DVector<f64>,
}

impl Postural {
    /// Task on every movable joint, holding the joint positions of `data`.
    pub fn new(model: &Model, data: &Data) -> Result<Self, WbcError> {
        let nj = model.joint_names().len();
        let q_index: Vec<usize> = (0..nj).map(|j| model.joint_q_index(j)).collect();
        let reference = DVector::from_iterator(nj, q_index.iter().map(|&i| data.q()[i]));
        Ok(Self {
            nq: model.nq(),
            nv: model.nv(),
            v_index: joint_v_indices(model),
            q_index,
            gains: Gains::new(nj, DEFAULT_KP)?,
            reference,
            velocity_ref: DVector::zeros(nj),
            acceleration_ref: DVector::zeros(nj),
            error: DVector::zeros(nj),
            velocity_error: DVector::zeros(nj),
        })
    }

    /// Set the reference positions, velocities and accelerations of the movable joints.
    ///
    /// `q_ref` has one entry per movable joint (`joint_names` order) or is a whole
    /// configuration (size `nq`, whose base part is ignored); `qd_ref` and `qdd_ref` have one
    /// entry per movable joint.
    pub fn set_reference(
        &mut self,
        q_ref: &[f64],
        qd_ref: &[f64],
        qdd_ref: &[f64],
    ) -> Result<(), WbcError> {
        let nj = self.reference.len();
        let joints = self.joint_part(q_ref)?;
        check_vector("Postural reference", joints, nj)?;
        check_vector("Postural reference velocity", qd_ref, nj)?;
        check_vector("Postural reference acceleration", qdd_ref, nj)?;
        self.reference.copy_from_slice(joints);
        self.velocity_ref.copy_from_slice(qd_ref);
        self.acceleration_ref.copy_from_slice(qdd_ref);
        Ok(())
    }

    /// Set the reference positions with zero reference velocity and acceleration.
    pub fn set_position_reference(&mut self, q_ref: &[f64]) -> Result<(), WbcError> {
        let zeros = vec![0.0; self.reference.len()];
        self.set_reference(q_ref, &zeros, &zeros)
    }

    /// The joint part of a reference given as joints only or as a whole configuration.
    fn joint_part<'a>(&self, q_ref: &'a [f64]) -> Result<&'a [f64], WbcError> {
        let nj = self.reference.len();
        let nq = self.nq;
        match q_ref.len() {
            n if n == nj => Ok(q_ref),
            n if n == nq => Ok(&q_ref[nq - nj..]),
            n => Err(crate::error::WbcError::Dimension {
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

    /// The reference joint velocities.
    pub fn reference_velocity(&self) -> &DVector<f64> {
        &self.velocity_ref
    }

    /// The reference joint accelerations.
    pub fn reference_acceleration(&self) -> &DVector<f64> {
        &self.acceleration_ref
    }

    /// The gains.
    pub fn gains(&self) -> &Gains {
        &self.gains
    }

    /// The gains, to set `Kp` and `Kd`.
    pub fn gains_mut(&mut self) -> &mut Gains {
        &mut self.gains
    }

    /// `q_ref − q` on the movable joints at the last update.
    pub fn error(&self) -> &DVector<f64> {
        &self.error
    }

    /// `qd_ref − qd` on the movable joints at the last update.
    pub fn velocity_error(&self) -> &DVector<f64> {
        &self.velocity_error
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
        // A selects the joints: its zeros are there from the last update (see `TaskRows`).
        for (row, (&qi, &vi)) in self.q_index.iter().zip(&self.v_index).enumerate() {
            rows.a[(row, vi)] = 1.0;
            self.error[row] = self.reference[row] - data.q()[qi];
            self.velocity_error[row] = self.velocity_ref[row] - data.v()[vi];
            rows.b[row] = self.acceleration_ref[row];
        }
        self.gains.add_feedback(
            lambda,
            self.error.as_slice(),
            self.velocity_error.as_slice(),
            rows.b.as_mut_slice(),
        );
        Ok(())
    }

    fn as_any_mut(&mut self) -> &mut dyn Any {
        self
    }
}
