//! The immutable kinematic tree: bodies, joints, frames, inertias and limits.

use std::collections::HashMap;
use std::path::Path;

use nalgebra::{DVector, Isometry3, Matrix3, Translation3, Unit, UnitQuaternion, Vector3};

use super::assembly::Actuator;
use super::error::{closest_names, ModelError};
use super::mujoco::{self, MujocoModel};
use super::urdf;

/// Index of a frame (a URDF link, or a MuJoCo body or site) in [`Model::frame_names`].
pub type FrameId = usize;

/// How a URDF becomes a model.
#[derive(Clone, Debug, Default)]
pub struct ModelOptions {
    /// Give the root link a free joint (MuJoCo's convention: `q = [p, quat(w,x,y,z), joints]`).
    pub floating_base: bool,
    /// Joints turned into fixed joints at the given position (name, value), for a reduced model.
    pub locked_joints: Vec<(String, f64)>,
}

/// The joint that moves a body relative to its parent body.
#[derive(Clone, Copy, Debug, PartialEq)]
pub(crate) enum JointKind {
    /// The root body of a fixed-base model: welded to the world.
    Welded,
    /// The root body of a floating-base model (MuJoCo's free joint).
    Free,
    /// Rotation about a unit axis of the body frame (revolute and continuous joints).
    Revolute(Vector3<f64>),
    /// Translation along a unit axis of the body frame.
    Prismatic(Vector3<f64>),
}

impl JointKind {
    /// Transform of a one-dof joint at position `q`, in its own frame (identity otherwise).
    pub(crate) fn motion(&self, q: f64) -> Isometry3<f64> {
        match self {
            JointKind::Revolute(axis) => Isometry3::from_parts(
                Translation3::identity(),
                UnitQuaternion::from_axis_angle(&Unit::new_unchecked(*axis), q),
            ),
            JointKind::Prismatic(axis) => {
                Isometry3::from_parts(Translation3::from(axis * q), UnitQuaternion::identity())
            }
            JointKind::Welded | JointKind::Free => Isometry3::identity(),
        }
    }
}

/// A rigid body: the child link of a movable joint (or the root link) together with every link
/// attached to it by fixed joints, whose inertias are merged into it.
#[derive(Clone, Debug)]
pub(crate) struct Body {
    /// Parent body (a body's parent has a smaller index; unused for the root).
    pub parent: usize,
    /// Pose of the joint frame (= this body's frame at zero joint position) in the parent body frame.
    pub placement: Isometry3<f64>,
    /// The joint between the parent body and this body.
    pub joint: JointKind,
    /// Mass of the merged links.
    pub mass: f64,
    /// Centre of mass in the body frame.
    pub com: Vector3<f64>,
    /// Rotational inertia about the centre of mass, in body axes.
    pub inertia_com: Matrix3<f64>,
    /// First dof of the joint in `v` (meaningless for a welded root).
    pub first_dof: usize,
    /// Number of dofs of the joint (0, 1 or 6).
    pub ndof: usize,
    /// Index of the joint's coordinate(s) in `q`.
    pub q_index: usize,
    /// The deepest dof on the path from the world to this body (its own last dof, if any).
    pub last_support_dof: Option<usize>,
}

/// A frame: a URDF link or a MuJoCo body or site, rigidly attached to a body of the tree.
#[derive(Clone, Debug)]
pub(crate) struct Frame {
    /// The body that carries the link.
    pub body: usize,
    /// Pose of the link frame in the body frame (None: the body frame itself).
    pub placement: Option<Isometry3<f64>>,
    /// The parent link's frame (None for the root link).
    pub parent: Option<FrameId>,
}

/// An immutable kinematic tree read from URDF ([`Model::from_urdf_str`]) or from a compiled
/// MuJoCo model ([`Model::from_mujoco`]), with its inertias, limits and passive forces.
///
/// Coordinates follow MuJoCo: with a floating base `q = [p(3), quat(w,x,y,z), joints]` and
/// `v = [linear velocity of the base origin in world axes, angular velocity in base axes,
/// joint rates]`. Movable joints are ordered as MuJoCo orders the same URDF: depth-first over
/// the links from the root, the children of a link in the order their joints appear.
///
/// Mimic joints are independent joints (as in Pinocchio); constrain them with a task if needed.
/// Only the armature can be changed after construction.
#[derive(Clone, Debug)]
pub struct Model {
    pub(crate) bodies: Vec<Body>,
    pub(crate) frames: Vec<Frame>,
    pub(crate) frame_names: Vec<String>,
    pub(crate) frame_lookup: HashMap<String, FrameId>,
    pub(crate) joint_names: Vec<String>,
    /// Body of each dof.
    pub(crate) dof_body: Vec<usize>,
    /// Next dof towards the root on the path from the world (MuJoCo's `dof_parentid`).
    pub(crate) dof_parent: Vec<Option<usize>>,
    pub(crate) q_min: DVector<f64>,
    pub(crate) q_max: DVector<f64>,
    pub(crate) v_max: DVector<f64>,
    pub(crate) effort_max: DVector<f64>,
    pub(crate) armature: DVector<f64>,
    /// Viscous damping per dof.
    pub(crate) damping: DVector<f64>,
    /// Spring stiffness and rest position per movable joint.
    pub(crate) stiffness: DVector<f64>,
    pub(crate) spring_reference: DVector<f64>,
    pub(crate) actuators: Vec<Actuator>,
    /// Index in the MuJoCo model's `qpos`/`qvel` of each `q`/`v` entry.
    pub(crate) qpos_indices: Vec<usize>,
    pub(crate) dof_indices: Vec<usize>,
    pub(crate) nq: usize,
    pub(crate) nv: usize,
    pub(crate) floating_base: bool,
    pub(crate) gravity: Vector3<f64>,
    pub(crate) total_mass: f64,
}

impl Model {
    /// Read a URDF file.
    pub fn from_urdf_file(path: &Path, options: &ModelOptions) -> Result<Model, ModelError> {
        let xml = std::fs::read_to_string(path).map_err(|e| ModelError::Io {
            path: path.display().to_string(),
            message: e.to_string(),
        })?;
        Model::from_urdf_str(&xml, options)
    }

    /// Read a URDF from its text.
    pub fn from_urdf_str(xml: &str, options: &ModelOptions) -> Result<Model, ModelError> {
        urdf::build(xml, options)
    }

    /// Build the model of a compiled MuJoCo model from its arrays (see [`MujocoModel`] for
    /// what is supported, refused and ignored).
    pub fn from_mujoco(arrays: &MujocoModel) -> Result<Model, ModelError> {
        mujoco::build(arrays)
    }

    /// Number of position coordinates.
    pub fn nq(&self) -> usize {
        self.nq
    }

    /// Number of velocity coordinates (dofs).
    pub fn nv(&self) -> usize {
        self.nv
    }

    /// Whether the root link has a free joint.
    pub fn is_floating_base(&self) -> bool {
        self.floating_base
    }

    /// Names of the movable joints (not the free joint), in `q` order.
    pub fn joint_names(&self) -> &[String] {
        &self.joint_names
    }

    /// Index in `q` of movable joint `j` (`7 + j` with a floating base).
    pub fn joint_q_index(&self, j: usize) -> usize {
        j + self.base_nq()
    }

    /// Index in `v` of movable joint `j` (`6 + j` with a floating base).
    pub fn joint_v_index(&self, j: usize) -> usize {
        j + self.base_nv()
    }

    /// Index in `q` of every movable joint, in joint order.
    pub(crate) fn joint_q_indices(&self) -> Vec<usize> {
        (0..self.joint_names.len())
            .map(|j| self.joint_q_index(j))
            .collect()
    }

    /// Index in `v` of every movable joint, in joint order.
    pub(crate) fn joint_v_indices(&self) -> Vec<usize> {
        (0..self.joint_names.len())
            .map(|j| self.joint_v_index(j))
            .collect()
    }

    /// Index of a movable joint by name.
    pub fn joint_id(&self, name: &str) -> Result<usize, ModelError> {
        self.joint_names
            .iter()
            .position(|n| n == name)
            .ok_or_else(|| ModelError::UnknownJoint {
                name: name.to_string(),
                closest: closest_names(name, &self.joint_names, 3),
            })
    }

    /// Names of every frame: one per URDF link, in MuJoCo's body order (for a MuJoCo model:
    /// every body but the world, then every site).
    pub fn frame_names(&self) -> &[String] {
        &self.frame_names
    }

    /// The frame of the link `name`; the error lists the closest names.
    pub fn frame_id(&self, name: &str) -> Result<FrameId, ModelError> {
        self.frame_lookup
            .get(name)
            .copied()
            .ok_or_else(|| ModelError::UnknownFrame {
                name: name.to_string(),
                closest: closest_names(name, &self.frame_names, 3),
            })
    }

    /// The frame of the parent link of frame `f` (None for the root link).
    pub fn frame_parent(&self, f: FrameId) -> Option<FrameId> {
        self.frames[f].parent
    }

    /// Total mass of the robot.
    pub fn total_mass(&self) -> f64 {
        self.total_mass
    }

    /// Lower position limits per movable joint (`-inf` for continuous or unlimited joints).
    pub fn q_min(&self) -> &DVector<f64> {
        &self.q_min
    }

    /// Upper position limits per movable joint (`+inf` for continuous or unlimited joints).
    pub fn q_max(&self) -> &DVector<f64> {
        &self.q_max
    }

    /// Velocity limits per movable joint (`inf` when the URDF gives none or 0).
    pub fn v_max(&self) -> &DVector<f64> {
        &self.v_max
    }

    /// Effort limits per movable joint (`inf` when the URDF gives none or 0).
    pub fn effort_max(&self) -> &DVector<f64> {
        &self.effort_max
    }

    /// Armature (rotor inertia added to the diagonal of M) per movable joint.
    pub fn armature(&self) -> &DVector<f64> {
        &self.armature
    }

    /// Set the armature of every movable joint (finite, non-negative).
    pub fn set_armature(&mut self, values: &[f64]) -> Result<(), ModelError> {
        check_length("armature", values, self.joint_names.len())?;
        check_finite("armature", values)?;
        if let Some(index) = values.iter().position(|&a| a < 0.0) {
            return Err(ModelError::InvalidArmature {
                index,
                value: values[index],
            });
        }
        self.armature.as_mut_slice().copy_from_slice(values);
        Ok(())
    }

    /// Viscous damping per dof (MuJoCo's `dof_damping`; zero for a URDF). Its force `-d v`
    /// is part of [`bias_forces`](super::bias_forces) (with the sign that makes
    /// `M qdd + h = tau` hold).
    pub fn damping(&self) -> &DVector<f64> {
        &self.damping
    }

    /// Spring stiffness per movable joint (MuJoCo's `jnt_stiffness`; zero for a URDF). The
    /// spring force `-k (q - q_spring)` is part of [`bias_forces`](super::bias_forces) and
    /// [`gravity_forces`](super::gravity_forces).
    pub fn stiffness(&self) -> &DVector<f64> {
        &self.stiffness
    }

    /// Spring rest position per movable joint (MuJoCo's `qpos_spring`).
    pub fn spring_reference(&self) -> &DVector<f64> {
        &self.spring_reference
    }

    /// The actuators that drive joints, in MuJoCo's actuator order (empty for a URDF): a unit-
    /// gain motor produces the torque `tau` of its joint with `ctrl[index] = tau / gear`.
    pub fn actuators(&self) -> &[Actuator] {
        &self.actuators
    }

    /// Index in the MuJoCo model's `qpos` of each entry of `q` (`0..nq` unless the model is a
    /// subtree, see [`MujocoModel::subtree`]): `q = qpos[qpos_indices]`.
    pub fn qpos_indices(&self) -> &[usize] {
        &self.qpos_indices
    }

    /// Index in the MuJoCo model's `qvel` of each entry of `v`: `v = qvel[dof_indices]`.
    pub fn dof_indices(&self) -> &[usize] {
        &self.dof_indices
    }

    /// Gravity acceleration in world axes.
    pub fn gravity(&self) -> Vector3<f64> {
        self.gravity
    }

    /// Zero joint positions, base at the origin with the identity quaternion.
    pub fn neutral_configuration(&self) -> DVector<f64> {
        let mut q = DVector::zeros(self.nq);
        if self.floating_base {
            q[3] = 1.0;
        }
        q
    }

    fn base_nq(&self) -> usize {
        if self.floating_base {
            7
        } else {
            0
        }
    }

    fn base_nv(&self) -> usize {
        if self.floating_base {
            6
        } else {
            0
        }
    }
}

/// Reject a vector whose length is not `expected`.
pub(crate) fn check_length(
    what: &'static str,
    x: &[f64],
    expected: usize,
) -> Result<(), ModelError> {
    if x.len() == expected {
        Ok(())
    } else {
        Err(ModelError::DimensionMismatch {
            what,
            expected,
            got: x.len(),
        })
    }
}

/// Reject a vector with a NaN or infinite entry.
pub(crate) fn check_finite(what: &'static str, x: &[f64]) -> Result<(), ModelError> {
    match crate::checks::first_non_finite(x) {
        Some((index, value)) => Err(ModelError::NonFinite { what, index, value }),
        None => Ok(()),
    }
}
