//! Gaze task: point an axis of a frame (a camera, a head) at a target point.

use std::any::Any;

use nalgebra::{DMatrix, Matrix2x3, Vector2, Vector3};

use crate::error::WbcError;
use crate::model::{frame_jacobian, Data, FrameId, Model};
use crate::tasks::{TaskKernel, TaskRows};
use crate::variables::check_finite;

/// Two rows that turn the axis `a` of a frame towards a target point `t` (world).
///
/// With `ĝ` the unit direction from the frame origin to the target in frame axes and `e₁, e₂`
/// an orthonormal pair perpendicular to `a`, the task quantity is `s = [e₁·ĝ, e₂·ĝ]` (the sines
/// of the pointing error about two axes, zero when `a` points at the target); the rows are
/// `A = ∂s/∂q` and `b = −lambda s`. Only the two directions that move the line of sight are
/// constrained — the roll about `a` and the distance to the target stay free, as OpenSoT's
/// Gaze, which keeps two rows of an orientation task.
///
/// `s` is also zero when `a` points exactly away from the target (an unstable equilibrium the
/// task leaves at the slightest disturbance). A target at the frame origin has no direction:
/// the rows are then zero.
pub struct Gaze {
    frame: FrameId,
    nv: usize,
    axis: Vector3<f64>,
    perpendicular: Matrix2x3<f64>,
    target: Vector3<f64>,
    s: Vector2<f64>,
    jacobian: DMatrix<f64>,
}

impl Gaze {
    /// Point `axis` (frame axes, non-zero; normalised) of `frame`; the target is set 1 m along
    /// the axis from the pose of `data`, so a new task holds the current line of sight.
    pub fn new(
        model: &Model,
        data: &Data,
        frame: &str,
        axis: &Vector3<f64>,
    ) -> Result<Self, WbcError> {
        let frame = model.frame_id(frame)?;
        check_finite("Gaze axis", axis.as_slice())?;
        let norm = axis.norm();
        if norm < 1e-9 {
            return Err(WbcError::InvalidArgument(
                "Gaze axis must be a non-zero vector".into(),
            ));
        }
        let axis = axis / norm;
        let pose = data.frame_pose(frame);
        Ok(Self {
            frame,
            nv: model.nv(),
            axis,
            perpendicular: perpendicular_pair(&axis),
            target: pose.translation.vector + pose.rotation * axis,
            s: Vector2::zeros(),
            jacobian: DMatrix::zeros(6, model.nv()),
        })
    }

    /// Set the target point (world).
    pub fn set_target(&mut self, target: &Vector3<f64>) -> Result<(), WbcError> {
        check_finite("Gaze target", target.as_slice())?;
        self.target = *target;
        Ok(())
    }

    /// Same as [`Gaze::set_target`] (the name every task shares).
    pub fn set_reference(&mut self, target: &Vector3<f64>) -> Result<(), WbcError> {
        self.set_target(target)
    }

    /// The target point.
    pub fn target(&self) -> &Vector3<f64> {
        &self.target
    }

    /// The pointing error `s = [e₁·ĝ, e₂·ĝ]` at the last update.
    pub fn pointing_error(&self) -> &Vector2<f64> {
        &self.s
    }

    /// The unit axis (frame axes).
    pub fn axis(&self) -> &Vector3<f64> {
        &self.axis
    }
}

/// Two unit vectors perpendicular to the unit vector `a` and to each other (rows).
fn perpendicular_pair(a: &Vector3<f64>) -> Matrix2x3<f64> {
    // Cross with the coordinate axis least aligned with `a`: never near-parallel.
    let i = a.iamin();
    let e1 = a.cross(&Vector3::ith(i, 1.0)).normalize();
    let e2 = a.cross(&e1);
    Matrix2x3::from_rows(&[e1.transpose(), e2.transpose()])
}

impl TaskKernel for Gaze {
    fn kind(&self) -> &'static str {
        "Gaze"
    }

    fn rows(&self) -> usize {
        2
    }

    fn variable_size(&self) -> usize {
        self.nv
    }

    fn compute(
        &mut self,
        model: &Model,
        data: &mut Data,
        lambda: f64,
        rows: TaskRows<'_>,
    ) -> Result<(), WbcError> {
        let pose = data.frame_pose(self.frame);
        let r = self.target - pose.translation.vector;
        let g = pose.rotation.inverse_transform_vector(&r);
        let rho = g.norm();
        rows.a.fill(0.0);
        if rho < 1e-9 {
            self.s.fill(0.0);
            rows.b.fill(0.0);
            return Ok(());
        }
        let g_hat = g / rho;
        self.s = self.perpendicular * g_hat;
        // ds = (E − s ĝᵀ)/ρ · dg, with dg = Rᵀ (r × ω − v) for the frame's twist (v, ω).
        let rt = pose.rotation.to_rotation_matrix().matrix().transpose();
        let m = (self.perpendicular - self.s * g_hat.transpose()) / rho * rt;
        frame_jacobian(model, data, self.frame, &mut self.jacobian);
        for j in 0..self.nv {
            let lin = self.jacobian.fixed_view::<3, 1>(0, j);
            let ang = self.jacobian.fixed_view::<3, 1>(3, j);
            let col = m * (r.cross(&ang) - lin);
            rows.a.fixed_view_mut::<2, 1>(0, j).copy_from(&col);
        }
        rows.b[0] = -lambda * self.s[0];
        rows.b[1] = -lambda * self.s[1];
        Ok(())
    }

    fn as_any_mut(&mut self) -> &mut dyn Any {
        self
    }
}
