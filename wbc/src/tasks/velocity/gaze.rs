//! Gaze task: point an axis of a frame (a camera, a head) at a target point.

use nalgebra::{DMatrix, DVector, Matrix2x3, Vector2, Vector3};

use crate::checks::check_finite;
use crate::error::WbcError;
use crate::model::{frame_jacobian, Data, FrameId, Model};
use crate::tasks::{Law, TaskKernel};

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
    /// Target minus frame origin (world axes), its distance `ρ` and its direction `ĝ` in
    /// frame axes, at the last update.
    r: Vector3<f64>,
    rho: f64,
    g_hat: Vector3<f64>,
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
            r: Vector3::zeros(),
            rho: 0.0,
            g_hat: Vector3::zeros(),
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

    fn compute_error(
        &mut self,
        _model: &Model,
        data: &mut Data,
        error: &mut DVector<f64>,
    ) -> Result<(), WbcError> {
        let pose = data.frame_pose(self.frame);
        self.r = self.target - pose.translation.vector;
        let g = pose.rotation.inverse_transform_vector(&self.r);
        self.rho = g.norm();
        if self.rho < 1e-9 {
            self.s.fill(0.0);
        } else {
            self.g_hat = g / self.rho;
            self.s = self.perpendicular * self.g_hat;
        }
        error[0] = -self.s[0];
        error[1] = -self.s[1];
        Ok(())
    }

    fn compute_jacobian(
        &mut self,
        model: &Model,
        data: &mut Data,
        jacobian: &mut DMatrix<f64>,
    ) -> Result<(), WbcError> {
        jacobian.fill(0.0);
        if self.rho < 1e-9 {
            return Ok(());
        }
        // ds = (E − s ĝᵀ)/ρ · dg, with dg = Rᵀ (r × ω − v) for the frame's twist (v, ω).
        let pose = data.frame_pose(self.frame);
        let rt = pose.rotation.to_rotation_matrix().matrix().transpose();
        let m = (self.perpendicular - self.s * self.g_hat.transpose()) / self.rho * rt;
        frame_jacobian(model, data, self.frame, &mut self.jacobian);
        for j in 0..self.nv {
            let lin = self.jacobian.fixed_view::<3, 1>(0, j);
            let ang = self.jacobian.fixed_view::<3, 1>(3, j);
            let col = m * (self.r.cross(&ang) - lin);
            jacobian.fixed_view_mut::<2, 1>(0, j).copy_from(&col);
        }
        Ok(())
    }

    fn law(&mut self, _model: &Model, _data: &mut Data) -> Result<Law<'_>, WbcError> {
        Ok(Law::Velocity { feed_forward: None })
    }
}
