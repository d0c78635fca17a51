//! Forward kinematics: poses, velocities and velocity-product accelerations of every body.

use nalgebra::{Isometry3, Quaternion, Translation3, Unit, UnitQuaternion, Vector3};

use super::data::Data;
use super::error::ModelError;
use super::model::{check_finite, check_length, Body, JointKind, Model};
use super::spatial::Motion;

/// Quaternions whose norm is within this of 1 are normalised; others are rejected.
///
/// Integration drift (e.g. MuJoCo's `qpos` after many steps) is tolerated and, as MuJoCo does,
/// normalised away; a larger error means the caller passed something that is not a rotation.
pub const QUATERNION_NORM_TOLERANCE: f64 = 1e-3;

/// Set the state and run the forward kinematics (poses and velocities of every body and frame).
///
/// `q` and `v` follow MuJoCo's conventions (see [`Model`]). Rejects wrong lengths, NaN/inf
/// entries and a base quaternion whose norm is not within [`QUATERNION_NORM_TOLERANCE`] of 1;
/// a nearly unit quaternion is normalised (and stored normalised in [`Data::q`]). On error the
/// previous state is kept.
pub fn set_state(model: &Model, data: &mut Data, q: &[f64], v: &[f64]) -> Result<(), ModelError> {
    check_length("q", q, model.nq)?;
    check_length("v", v, model.nv)?;
    check_finite("q", q)?;
    check_finite("v", v)?;
    let norm = if model.floating_base {
        quaternion_norm(q)?
    } else {
        1.0
    };
    data.q.as_mut_slice().copy_from_slice(q);
    data.v.as_mut_slice().copy_from_slice(v);
    if model.floating_base {
        data.q.rows_mut(3, 4).unscale_mut(norm);
    }
    forward_kinematics(model, data);
    Ok(())
}

fn quaternion_norm(q: &[f64]) -> Result<f64, ModelError> {
    let quaternion = [q[3], q[4], q[5], q[6]];
    let norm = quaternion.iter().map(|x| x * x).sum::<f64>().sqrt();
    if (norm - 1.0).abs() <= QUATERNION_NORM_TOLERANCE {
        Ok(norm)
    } else {
        Err(ModelError::InvalidQuaternion { quaternion, norm })
    }
}

/// Poses, dof motions, velocities and bias accelerations from `data.q` and `data.v`.
pub(crate) fn forward_kinematics(model: &Model, data: &mut Data) {
    for (b, body) in model.bodies.iter().enumerate() {
        match body.joint {
            JointKind::Welded => {
                data.body_velocity[b] = Motion::zero();
                data.body_bias_acceleration[b] = Motion::zero();
            }
            JointKind::Free => free_joint(data, b),
            JointKind::Revolute(axis) => one_dof_joint(data, body, b, axis, true),
            JointKind::Prismatic(axis) => one_dof_joint(data, body, b, axis, false),
        }
    }
    for (f, frame) in model.frames.iter().enumerate() {
        let body = &data.body_pose[frame.body];
        // Most frames are the link of their body: skip the product with the identity.
        data.frame_pose[f] = match &frame.placement {
            Some(placement) => body * placement,
            None => *body,
        };
    }
    data.inertia_valid = false;
    data.composite_valid = false;
}

/// MuJoCo's free joint: translations along the world axes, rotations about the body axes at
/// the body origin.
fn free_joint(data: &mut Data, b: usize) {
    let q = &data.q;
    let p = Vector3::new(q[0], q[1], q[2]);
    let rotation = UnitQuaternion::new_unchecked(Quaternion::new(q[3], q[4], q[5], q[6]));
    data.body_pose[b] = Isometry3::from_parts(Translation3::from(p), rotation);
    let r = rotation.to_rotation_matrix();
    for k in 0..3 {
        let axis = r.matrix().column(k).into_owned();
        data.dof_motion[k] = Motion {
            ang: Vector3::zeros(),
            lin: Vector3::ith(k, 1.0),
        };
        data.dof_motion[3 + k] = Motion {
            ang: axis,
            lin: p.cross(&axis),
        };
    }
    let linear = Vector3::new(data.v[0], data.v[1], data.v[2]);
    let w = rotation * Vector3::new(data.v[3], data.v[4], data.v[5]);
    data.body_velocity[b] = Motion {
        ang: w,
        lin: linear + p.cross(&w),
    };
    // Rotation dofs move with the body, translation dofs do not: sum Sdot qdot = (0, v x w).
    data.body_bias_acceleration[b] = Motion {
        ang: Vector3::zeros(),
        lin: linear.cross(&w),
    };
}

/// A revolute or prismatic joint: the child pose, its dof motion, velocity and bias acceleration.
fn one_dof_joint(data: &mut Data, body: &Body, b: usize, axis: Vector3<f64>, revolute: bool) {
    let parent = body.parent;
    let qj = data.q[body.q_index];
    // The joint frame in world (parent pose times the constant placement), then the joint motion.
    let parent_pose = &data.body_pose[parent];
    let joint_rotation = parent_pose.rotation * body.placement.rotation;
    let mut translation =
        parent_pose.translation.vector + parent_pose.rotation * body.placement.translation.vector;
    let a = joint_rotation * axis;
    let (rotation, s) = if revolute {
        let turn = UnitQuaternion::from_axis_angle(&Unit::new_unchecked(axis), qj);
        // Rotation about the axis through the body origin.
        (
            joint_rotation * turn,
            Motion {
                ang: a,
                lin: translation.cross(&a),
            },
        )
    } else {
        translation += a * qj;
        (
            joint_rotation,
            Motion {
                ang: Vector3::zeros(),
                lin: a,
            },
        )
    };
    let rate = s * data.v[body.first_dof];
    let parent_velocity = data.body_velocity[parent];
    data.body_pose[b] = Isometry3::from_parts(Translation3::from(translation), rotation);
    data.dof_motion[body.first_dof] = s;
    data.body_velocity[b] = parent_velocity + rate;
    data.body_bias_acceleration[b] =
        data.body_bias_acceleration[parent] + parent_velocity.cross(&rate);
}
