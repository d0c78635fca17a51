//! Rigid-body model read from URDF or a compiled MuJoCo model: kinematics and dynamics in
//! MuJoCo's conventions.
//!
//! [`Model`] is the immutable kinematic tree, [`Data`] its workspace (Pinocchio's split): call
//! [`set_state`] once per state, then any algorithm. All quantities are in world axes;
//! Jacobians are `[linear; angular]`; a floating base uses MuJoCo's free-joint coordinates.
//!
//! Internally the algorithms (Featherstone's recursive RNEA and CRBA over a parent array, and
//! Jacobians by walking the path to the world) work with spatial vectors at the world origin
//! (see `spatial`), so every result is directly the world-frame quantity MuJoCo reports.
//!
//! MuJoCo agreement: compile the same URDF with
//! `<mujoco><compiler fusestatic="false" discardvisual="true" inertiafromgeom="false"
//! balanceinertia="false" boundmass="0" boundinertia="0"/></mujoco>` after `<robot>` (so that
//! every link stays a body and MuJoCo uses the URDF inertias unchanged; links without
//! `<inertial>` are massless in both), add a free joint to the root body for a floating base,
//! and set the same armature in both. `mj_rne` leaves the armature out of `M qdd`;
//! [`inverse_dynamics`] includes it, consistently with [`mass_matrix`].

mod assembly;
mod centroidal;
mod com;
mod crba;
mod data;
mod error;
mod jacobian;
mod kinematics;
#[allow(clippy::module_inception)] // `model::model` holds the `Model` type, one file per concept.
mod model;
mod mujoco;
mod mujoco_subtree;
mod rnea;
pub mod spatial;
mod urdf;

pub use assembly::Actuator;
pub use centroidal::{
    centroidal_momentum, centroidal_momentum_jdot_v, centroidal_momentum_matrix,
    centroidal_momentum_matrix_into,
};
pub use com::{center_of_mass, com_jacobian, com_jacobian_into, com_jdot_v};
pub use crba::mass_matrix;
pub use data::Data;
pub use error::ModelError;
pub use jacobian::{
    frame_jacobian, frame_jacobian_at, frame_jacobian_into, frame_jdot_v, frame_jdot_v_at,
    frame_velocity, frame_velocity_at, point_jacobian,
};
pub use kinematics::{integrate, set_state, QUATERNION_NORM_TOLERANCE};
pub use model::{FrameId, Model, ModelOptions};
pub use mujoco::{
    MujocoActuator, MujocoBody, MujocoJoint, MujocoJointType, MujocoModel, MujocoSite, MujocoTendon,
};
pub use rnea::{bias_forces, gravity_forces, inverse_dynamics};
