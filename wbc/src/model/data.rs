//! The per-model workspace: the state and everything computed from it, allocated once.

use nalgebra::{DMatrix, DVector, Isometry3, Vector3};

use super::model::{FrameId, Model};
use super::spatial::{Force, Inertia, Motion};

/// Workspace of one [`Model`]: the current state `(q, v)`, the kinematics computed by
/// [`set_state`](super::set_state), and the buffers of the dynamics algorithms.
///
/// Every buffer is allocated by [`Data::new`] and the algorithms never allocate, except the
/// cache of [`point_jacobian`](super::point_jacobian), which grows by one entry the first time
/// a state asks for more distinct points than any state before.
#[derive(Clone, Debug)]
pub struct Data {
    pub(crate) q: DVector<f64>,
    pub(crate) v: DVector<f64>,
    /// World pose of every body.
    pub(crate) body_pose: Vec<Isometry3<f64>>,
    /// World pose of every frame.
    pub(crate) frame_pose: Vec<Isometry3<f64>>,
    /// Spatial velocity of every body.
    pub(crate) body_velocity: Vec<Motion>,
    /// Spatial acceleration of every body at zero joint acceleration and without gravity
    /// (the velocity-product terms `sum Sdot qdot` along the path from the world).
    pub(crate) body_bias_acceleration: Vec<Motion>,
    /// Motion of every dof (the columns of the body Jacobians), at the current q.
    pub(crate) dof_motion: Vec<Motion>,
    /// World spatial inertia of every body, valid when `inertia_valid`.
    pub(crate) inertia: Vec<Inertia>,
    /// Inertia of the subtree of every body, valid when `composite_valid`.
    pub(crate) composite: Vec<Inertia>,
    pub(crate) inertia_valid: bool,
    pub(crate) composite_valid: bool,
    /// RNEA buffers.
    pub(crate) acceleration: Vec<Motion>,
    pub(crate) force: Vec<Force>,
    pub(crate) mass_matrix: DMatrix<f64>,
    pub(crate) tau: DVector<f64>,
    /// `mass_matrix` holds `M` of the current state with the armature `mass_armature`.
    pub(crate) mass_valid: bool,
    pub(crate) mass_armature: DVector<f64>,
    /// `h = C v + g` of the current state, valid when `bias_valid` (the tasks and constraints
    /// of one stack update read it several times).
    pub(crate) bias: DVector<f64>,
    pub(crate) bias_valid: bool,
    /// Jacobians of points fixed in frames, each computed once per state (the contacts'
    /// Jacobians are read by the dynamics, the torque limits, the contact tasks and the
    /// computed torque of one control step).
    pub(crate) point_jacobians: Vec<PointJacobian>,
}

/// A cached Jacobian of the point at `offset` (frame axes) fixed in frame `frame`.
#[derive(Clone, Debug)]
pub(crate) struct PointJacobian {
    pub(crate) frame: FrameId,
    pub(crate) offset: Vector3<f64>,
    /// `jacobian` is the point's Jacobian at the current state.
    pub(crate) valid: bool,
    pub(crate) jacobian: DMatrix<f64>,
}

impl Data {
    /// A workspace for `model`, at the neutral configuration with zero velocity.
    pub fn new(model: &Model) -> Data {
        let nb = model.bodies.len();
        let mut data = Data {
            q: model.neutral_configuration(),
            v: DVector::zeros(model.nv),
            body_pose: vec![Isometry3::identity(); nb],
            frame_pose: vec![Isometry3::identity(); model.frames.len()],
            body_velocity: vec![Motion::zero(); nb],
            body_bias_acceleration: vec![Motion::zero(); nb],
            dof_motion: vec![Motion::zero(); model.nv],
            inertia: vec![Inertia::default(); nb],
            composite: vec![Inertia::default(); nb],
            inertia_valid: false,
            composite_valid: false,
            acceleration: vec![Motion::zero(); nb],
            force: vec![Force::default(); nb],
            mass_matrix: DMatrix::zeros(model.nv, model.nv),
            tau: DVector::zeros(model.nv),
            mass_valid: false,
            mass_armature: DVector::zeros(model.armature.len()),
            bias: DVector::zeros(model.nv),
            bias_valid: false,
            point_jacobians: Vec::new(),
        };
        super::kinematics::forward_kinematics(model, &mut data);
        data
    }

    /// The configuration of the last [`set_state`](super::set_state) (quaternion normalised).
    pub fn q(&self) -> &DVector<f64> {
        &self.q
    }

    /// The velocity of the last [`set_state`](super::set_state).
    pub fn v(&self) -> &DVector<f64> {
        &self.v
    }

    /// World pose of frame `f` (panics if `f` is not a frame of the model).
    pub fn frame_pose(&self, f: FrameId) -> &Isometry3<f64> {
        &self.frame_pose[f]
    }
}
