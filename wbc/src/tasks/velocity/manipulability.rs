//! Manipulability task: move the joints up the gradient of a frame's manipulability.

use nalgebra::{DMatrix, DVector};

use super::gradient::{JointGradient, DEFAULT_STEP};
use super::select_joints;
use crate::error::WbcError;
use crate::model::{frame_jacobian, Data, FrameId, Model};
use crate::tasks::{Law, TaskKernel};

/// `qdot_j ≈ lambda ∂w/∂q_j` for every movable joint, with Yoshikawa's manipulability
/// `w(q) = sqrt(det(J Jᵀ))` of the frame's Jacobian `J` (6 rows, the movable joints' columns).
///
/// With fewer joints than rows `J Jᵀ` is singular, so `w = sqrt(det(Jᵀ J))` is used instead:
/// in both cases `w` is the product of the singular values of `J`. The gradient is taken by
/// central differences of the model ([`JointGradient`]). One row per movable joint (`A = I` on
/// a fixed base); the floating base, which does not change `w`, is left free.
pub struct Manipulability {
    frame: FrameId,
    nv: usize,
    v_index: Vec<usize>,
    gradient: JointGradient,
    grad: DVector<f64>,
    buffers: Buffers,
    value: f64,
}

/// Workspace of one evaluation of `w`.
struct Buffers {
    jacobian: DMatrix<f64>,
    joints: DMatrix<f64>,
    gram: DMatrix<f64>,
}

impl Manipulability {
    /// Task on the manipulability of `frame`.
    pub fn new(model: &Model, frame: &str) -> Result<Self, WbcError> {
        let frame = model.frame_id(frame)?;
        let nj = model.joint_names().len();
        let m = nj.min(6);
        Ok(Self {
            frame,
            nv: model.nv(),
            v_index: model.joint_v_indices(),
            gradient: JointGradient::new(model, DEFAULT_STEP)?,
            grad: DVector::zeros(model.nv()),
            buffers: Buffers {
                jacobian: DMatrix::zeros(6, model.nv()),
                joints: DMatrix::zeros(6, nj),
                gram: DMatrix::zeros(m, m),
            },
            value: 0.0,
        })
    }

    /// `w` at the state of `data`.
    pub fn manipulability(&mut self, model: &Model, data: &Data) -> f64 {
        self.buffers.value(model, data, self.frame, &self.v_index)
    }

    /// `w` at the last update.
    pub fn last_manipulability(&self) -> f64 {
        self.value
    }

    /// The gradient (size `nv`, zero on the base) at the last update.
    pub fn gradient(&self) -> &DVector<f64> {
        &self.grad
    }
}

impl Buffers {
    fn value(&mut self, model: &Model, data: &Data, frame: FrameId, v_index: &[usize]) -> f64 {
        frame_jacobian(model, data, frame, &mut self.jacobian);
        for (c, &vi) in v_index.iter().enumerate() {
            self.joints.set_column(c, &self.jacobian.column(vi));
        }
        if self.gram.nrows() == 6 {
            self.gram
                .gemm(1.0, &self.joints, &self.joints.transpose(), 0.0);
        } else {
            self.gram.gemm_tr(1.0, &self.joints, &self.joints, 0.0);
        }
        determinant_in_place(&mut self.gram).max(0.0).sqrt()
    }
}

/// Determinant by Gaussian elimination with partial pivoting; overwrites `m`, no allocation.
fn determinant_in_place(m: &mut DMatrix<f64>) -> f64 {
    let n = m.nrows();
    let mut det = 1.0;
    for k in 0..n {
        let (pivot, _) = (k..n)
            .map(|i| (i, m[(i, k)].abs()))
            .fold(
                (k, -1.0),
                |best, cur| if cur.1 > best.1 { cur } else { best },
            );
        if m[(pivot, k)] == 0.0 {
            return 0.0;
        }
        if pivot != k {
            m.swap_rows(k, pivot);
            det = -det;
        }
        det *= m[(k, k)];
        for i in k + 1..n {
            let factor = m[(i, k)] / m[(k, k)];
            for j in k..n {
                m[(i, j)] -= factor * m[(k, j)];
            }
        }
    }
    det
}

impl TaskKernel for Manipulability {
    fn kind(&self) -> &'static str {
        "Manipulability"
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
        let (frame, v_index, buffers) = (self.frame, &self.v_index, &mut self.buffers);
        self.value = buffers.value(model, data, frame, v_index);
        self.gradient.compute(
            model,
            data.q(),
            |m, d| buffers.value(m, d, frame, v_index),
            &mut self.grad,
        )?;
        for (row, &vi) in v_index.iter().enumerate() {
            error[row] = self.grad[vi];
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
