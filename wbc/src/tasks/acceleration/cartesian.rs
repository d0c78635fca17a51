//! Cartesian task at acceleration level: the 6D pose of a distal frame relative to a base
//! frame (or the world), driven by a PD law with feed-forward twist and acceleration.

use nalgebra::{Isometry3, Vector3, Vector6};

use super::gains::{Gains, DEFAULT_KP};
use crate::checks::check_finite;
use crate::error::WbcError;
use crate::model::{frame_jdot_v, frame_velocity, Data, FrameId, Model};
use crate::tasks::velocity;
use crate::tasks::{Law, TaskKernel};

pub use crate::tasks::velocity::cartesian::WORLD;

/// `A qddot ≈ b` with `A = J` the relative Jacobian of the velocity-level
/// [`velocity::Cartesian`] task and
///
/// ```text
/// b = a_ref + Kd (v_ref − v) + λ Kp e − J̇ v        (6 rows, [linear; angular])
/// ```
///
/// `e` is the velocity task's error (`p_ref − p` and the rotation vector of `R_ref Rᵀ`, see
/// [`velocity::orientation_error`]; the same code computes it), `v = J v` the twist of the
/// distal frame relative to the base and `J̇ v` its acceleration at zero joint acceleration,
/// everything in the base frame's axes (world axes for `"world"`). With a moving base frame
/// the relative acceleration includes the base's rotation:
/// for `Δ = p_d − p_b`, `u = v_d − v_b − ω_b × Δ`,
/// `J̇v_lin = R_bᵀ (J̇v_d − J̇v_b − α⁰_b × Δ − ω_b × (v_d − v_b) − ω_b × u)` and
/// `J̇v_ang = R_bᵀ (α⁰_d − α⁰_b − ω_b × (ω_d − ω_b))` (`⁰`: at zero joint acceleration).
///
/// Gains: [`Gains`] (`Kp = 100`, `Kd = 2 √Kp = 20` by default; `Kd` stays `2 √Kp` until set).
/// `λ` (the task's `lambda`, 1 by default) multiplies `Kp` as in OpenSoT. The orientation rows
/// are exact to first order in the error (`ë_o = α_ref − α` at `e_o = 0`). A new task holds
/// the pose at construction with zero twist and acceleration.
pub struct Cartesian {
    pose_task: velocity::Cartesian,
    nv: usize,
    gains: Gains,
    twist_ref: Vector6<f64>,
    acc_ref: Vector6<f64>,
    twist: Vector6<f64>,
    drift: Vector6<f64>,
    velocity_error: Vector6<f64>,
    feed_forward: Vector6<f64>,
}

impl Cartesian {
    /// Task on frame `distal` relative to frame `base` (`"world"` for the world), holding the
    /// pose of `data`. Unknown frames are errors naming the closest frames.
    pub fn new(model: &Model, data: &Data, distal: &str, base: &str) -> Result<Self, WbcError> {
        let nv = model.nv();
        Ok(Self {
            pose_task: velocity::Cartesian::new(model, data, distal, base)?,
            nv,
            gains: Gains::new(6, DEFAULT_KP)?,
            twist_ref: Vector6::zeros(),
            acc_ref: Vector6::zeros(),
            twist: Vector6::zeros(),
            drift: Vector6::zeros(),
            velocity_error: Vector6::zeros(),
            feed_forward: Vector6::zeros(),
        })
    }

    /// Set the reference pose, twist `[v; ω]` and acceleration `[a; α]` (base axes).
    pub fn set_reference(
        &mut self,
        pose: &Isometry3<f64>,
        twist: &Vector6<f64>,
        acceleration: &Vector6<f64>,
    ) -> Result<(), WbcError> {
        check_finite("Cartesian reference twist", twist.as_slice())?;
        check_finite("Cartesian reference acceleration", acceleration.as_slice())?;
        self.pose_task.set_reference(pose)?;
        self.twist_ref = *twist;
        self.acc_ref = *acceleration;
        Ok(())
    }

    /// Set the reference pose with zero twist and acceleration (a set point).
    pub fn set_pose_reference(&mut self, pose: &Isometry3<f64>) -> Result<(), WbcError> {
        self.set_reference(pose, &Vector6::zeros(), &Vector6::zeros())
    }

    /// The reference pose.
    pub fn reference(&self) -> &Isometry3<f64> {
        self.pose_task.reference()
    }

    /// The reference twist.
    pub fn reference_twist(&self) -> &Vector6<f64> {
        &self.twist_ref
    }

    /// The reference acceleration.
    pub fn reference_acceleration(&self) -> &Vector6<f64> {
        &self.acc_ref
    }

    /// The gains.
    pub fn gains(&self) -> &Gains {
        &self.gains
    }

    /// The gains, to set `Kp` and `Kd`.
    pub fn gains_mut(&mut self) -> &mut Gains {
        &mut self.gains
    }

    /// The pose of the distal frame in the base frame at the last update.
    pub fn actual_pose(&self) -> &Isometry3<f64> {
        self.pose_task.actual_pose()
    }

    /// The twist of the distal frame relative to the base (base axes) at the last update.
    pub fn actual_twist(&self) -> &Vector6<f64> {
        &self.twist
    }

    /// `J̇ v` (base axes) at the last update.
    pub fn jdot_v(&self) -> &Vector6<f64> {
        &self.drift
    }

    /// `[p_ref − p; orientation error]` at the last update.
    pub fn error(&self) -> &Vector6<f64> {
        self.pose_task.error()
    }

    /// The distal frame.
    pub fn distal_frame(&self) -> FrameId {
        self.pose_task.distal_frame()
    }

    /// The base frame (`None` for the world).
    pub fn base_frame(&self) -> Option<FrameId> {
        self.pose_task.base_frame()
    }

    /// Relative twist and `J̇ v` (see the type's doc), into `self.twist`, `self.drift`.
    fn relative_motion(&mut self, model: &Model, data: &Data) {
        let distal = self.pose_task.distal_frame();
        let v_d = frame_velocity(model, data, distal);
        let a_d = frame_jdot_v(model, data, distal);
        let Some(base) = self.pose_task.base_frame() else {
            self.twist = v_d;
            self.drift = a_d;
            return;
        };
        let v_b = frame_velocity(model, data, base);
        let a_b = frame_jdot_v(model, data, base);
        let lin = |m: &Vector6<f64>| -> Vector3<f64> { m.fixed_rows::<3>(0).into_owned() };
        let ang = |m: &Vector6<f64>| -> Vector3<f64> { m.fixed_rows::<3>(3).into_owned() };
        let base_pose = data.frame_pose(base);
        let delta = data.frame_pose(distal).translation.vector - base_pose.translation.vector;
        let w_b = ang(&v_b);
        let dv = lin(&v_d) - lin(&v_b);
        let dw = ang(&v_d) - ang(&v_b);
        let u = dv - w_b.cross(&delta);
        let acc_lin =
            lin(&a_d) - lin(&a_b) - ang(&a_b).cross(&delta) - w_b.cross(&dv) - w_b.cross(&u);
        let acc_ang = ang(&a_d) - ang(&a_b) - w_b.cross(&dw);
        let rt = base_pose.rotation.inverse();
        self.twist.fixed_rows_mut::<3>(0).copy_from(&(rt * u));
        self.twist.fixed_rows_mut::<3>(3).copy_from(&(rt * dw));
        self.drift.fixed_rows_mut::<3>(0).copy_from(&(rt * acc_lin));
        self.drift.fixed_rows_mut::<3>(3).copy_from(&(rt * acc_ang));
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

    kinematics_of!(pose_task);

    fn law(&mut self, model: &Model, data: &mut Data) -> Result<Law<'_>, WbcError> {
        self.relative_motion(model, data);
        self.velocity_error = self.twist_ref - self.twist;
        self.feed_forward = self.acc_ref - self.drift;
        Ok(Law::Acceleration {
            gains: &self.gains,
            velocity_error: self.velocity_error.as_slice(),
            feed_forward: self.feed_forward.as_slice(),
        })
    }
}
