//! Cartesian task: the 6D pose of a distal frame relative to a base frame (or the world).

use nalgebra::{DMatrix, DVector, Isometry3, Matrix3, Vector3, Vector6};

use super::orientation::orientation_error;
use crate::checks::check_finite;
use crate::error::WbcError;
use crate::model::{frame_jacobian, Data, FrameId, Model};
use crate::tasks::{Law, TaskKernel};

/// The base frame name that means "the world".
pub const WORLD: &str = "world";

/// `A qdot ≈ b` with `A` the Jacobian of the distal frame's pose relative to the base frame
/// and `b = lambda · e + twist_ref` (6 rows, `[linear; angular]`).
///
/// Everything (reference, error, twist, rows of `A`) is expressed in the base frame's axes, as
/// in OpenSoT; with the base `"world"` that is the world axes. The relative Jacobian is that of
/// the distal origin's velocity seen from the moving base:
/// `J_lin = Rᵦᵀ (J_d,lin − J_b,lin + [p_d − p_b]× J_b,ang)`, `J_ang = Rᵦᵀ (J_d,ang − J_b,ang)`.
///
/// Errors: position `p_ref − p`; orientation [`orientation_error`] (the rotation vector of
/// `R_ref Rᵀ`). A new task's reference is the pose at construction.
pub struct Cartesian {
    distal: FrameId,
    base: Option<FrameId>,
    nv: usize,
    reference: Isometry3<f64>,
    twist_ref: Vector6<f64>,
    pose: Isometry3<f64>,
    error: Vector6<f64>,
    j_distal: DMatrix<f64>,
    j_base: DMatrix<f64>,
}

impl Cartesian {
    /// Task on frame `distal` relative to frame `base` (`"world"` for the world), holding the
    /// pose of `data`. Unknown frames are errors naming the closest frames.
    pub fn new(model: &Model, data: &Data, distal: &str, base: &str) -> Result<Self, WbcError> {
        let distal = model.frame_id(distal)?;
        let base = if base == WORLD {
            None
        } else {
            Some(model.frame_id(base)?)
        };
        let nv = model.nv();
        let mut task = Self {
            distal,
            base,
            nv,
            reference: Isometry3::identity(),
            twist_ref: Vector6::zeros(),
            pose: Isometry3::identity(),
            error: Vector6::zeros(),
            j_distal: DMatrix::zeros(6, nv),
            j_base: DMatrix::zeros(6, nv),
        };
        task.pose = task.relative_pose(data);
        task.reference = task.pose;
        Ok(task)
    }

    /// Set the reference pose (in base axes); the feed-forward twist is reset to zero.
    pub fn set_reference(&mut self, pose: &Isometry3<f64>) -> Result<(), WbcError> {
        self.set_reference_with_twist(pose, &Vector6::zeros())
    }

    /// Set the reference pose and the feed-forward twist `[v; ω]` (base axes).
    pub fn set_reference_with_twist(
        &mut self,
        pose: &Isometry3<f64>,
        twist: &Vector6<f64>,
    ) -> Result<(), WbcError> {
        check_finite(
            "Cartesian reference translation",
            pose.translation.vector.as_slice(),
        )?;
        check_finite(
            "Cartesian reference rotation",
            pose.rotation.coords.as_slice(),
        )?;
        check_finite("Cartesian reference twist", twist.as_slice())?;
        self.reference = *pose;
        self.twist_ref = *twist;
        Ok(())
    }

    /// The reference pose.
    pub fn reference(&self) -> &Isometry3<f64> {
        &self.reference
    }

    /// The feed-forward twist.
    pub fn reference_twist(&self) -> &Vector6<f64> {
        &self.twist_ref
    }

    /// The pose of the distal frame in the base frame at the last update.
    pub fn actual_pose(&self) -> &Isometry3<f64> {
        &self.pose
    }

    /// `[p_ref − p; orientation error]` at the last update.
    pub fn error(&self) -> &Vector6<f64> {
        &self.error
    }

    /// Position error `p_ref − p` at the last update.
    pub fn position_error(&self) -> Vector3<f64> {
        self.error.fixed_rows::<3>(0).into_owned()
    }

    /// Orientation error at the last update.
    pub fn orientation_error(&self) -> Vector3<f64> {
        self.error.fixed_rows::<3>(3).into_owned()
    }

    /// The distal frame.
    pub fn distal_frame(&self) -> FrameId {
        self.distal
    }

    /// The base frame (`None` for the world).
    pub fn base_frame(&self) -> Option<FrameId> {
        self.base
    }

    fn relative_pose(&self, data: &Data) -> Isometry3<f64> {
        let distal = data.frame_pose(self.distal);
        match self.base {
            None => *distal,
            Some(b) => data.frame_pose(b).inverse() * distal,
        }
    }

    /// Write the relative Jacobian (see the type's doc) into `a`.
    fn relative_jacobian(&mut self, model: &Model, data: &Data, a: &mut DMatrix<f64>) {
        frame_jacobian(model, data, self.distal, &mut self.j_distal);
        let Some(base) = self.base else {
            a.copy_from(&self.j_distal);
            return;
        };
        frame_jacobian(model, data, base, &mut self.j_base);
        let base_pose = data.frame_pose(base);
        let r = data.frame_pose(self.distal).translation.vector - base_pose.translation.vector;
        let rt: Matrix3<f64> = base_pose.rotation.to_rotation_matrix().matrix().transpose();
        let skew = r.cross_matrix();
        for j in 0..self.nv {
            let jd_lin = self.j_distal.fixed_view::<3, 1>(0, j);
            let jd_ang = self.j_distal.fixed_view::<3, 1>(3, j);
            let jb_lin = self.j_base.fixed_view::<3, 1>(0, j);
            let jb_ang = self.j_base.fixed_view::<3, 1>(3, j);
            let lin = rt * (jd_lin - jb_lin + skew * jb_ang);
            let ang = rt * (jd_ang - jb_ang);
            a.fixed_view_mut::<3, 1>(0, j).copy_from(&lin);
            a.fixed_view_mut::<3, 1>(3, j).copy_from(&ang);
        }
    }
}

impl TaskKernel for Cartesian {
    fn kind(&self) -> &'static str {
        "Cartesian"
    }

    fn rows(&self) -> usize {
        6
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
        self.pose = self.relative_pose(data);
        let e_p = self.reference.translation.vector - self.pose.translation.vector;
        let e_o = orientation_error(&self.reference.rotation, &self.pose.rotation);
        self.error.fixed_rows_mut::<3>(0).copy_from(&e_p);
        self.error.fixed_rows_mut::<3>(3).copy_from(&e_o);
        error.copy_from(&self.error);
        Ok(())
    }

    fn compute_jacobian(
        &mut self,
        model: &Model,
        data: &mut Data,
        jacobian: &mut DMatrix<f64>,
    ) -> Result<(), WbcError> {
        self.relative_jacobian(model, data, jacobian);
        Ok(())
    }

    fn law(&mut self, _model: &Model, _data: &mut Data) -> Result<Law<'_>, WbcError> {
        Ok(Law::Velocity {
            feed_forward: Some(self.twist_ref.as_slice()),
        })
    }
}
