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

/// `q ⊕ v dt`: the configuration reached from `q` at the constant velocity `v` after `dt`
/// (MuJoCo's `mj_integratePos`), written into `out` (size `nq`).
///
/// Joint coordinates advance by `v dt`. A floating base moves its position by its world
/// linear velocity and turns its quaternion by its body-frame angular velocity
/// (`quat ⊗ exp(ω dt / 2)`), normalised. Rejects wrong lengths, NaN/inf (`dt` too) and a base
/// quaternion that [`set_state`] would reject.
pub fn integrate(
    model: &Model,
    q: &[f64],
    v: &[f64],
    dt: f64,
    out: &mut [f64],
) -> Result<(), ModelError> {
    check_length("q", q, model.nq)?;
    check_length("v", v, model.nv)?;
    check_length("integrate output", out, model.nq)?;
    check_finite("q", q)?;
    check_finite("v", v)?;
    check_finite("dt", &[dt])?;
    out.copy_from_slice(q);
    for body in &model.bodies {
        match body.joint {
            JointKind::Welded => {}
            JointKind::Revolute(_) | JointKind::Prismatic(_) => {
                out[body.q_index] += v[body.first_dof] * dt;
            }
            JointKind::Free => {
                let (i, d) = (body.q_index, body.first_dof);
                let norm = quaternion_norm(&q[i..])?;
                for k in 0..3 {
                    out[i + k] += v[d + k] * dt;
                }
                let quat = UnitQuaternion::new_unchecked(Quaternion::new(
                    q[i + 3] / norm,
                    q[i + 4] / norm,
                    q[i + 5] / norm,
                    q[i + 6] / norm,
                ));
                let turn = UnitQuaternion::from_scaled_axis(
                    Vector3::new(v[d + 3], v[d + 4], v[d + 5]) * dt,
                );
                let next = (quat * turn).into_inner().normalize();
                out[i + 3..i + 7].copy_from_slice(&[next.w, next.i, next.j, next.k]);
            }
        }
    }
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
            JointKind::Revolute(axis) => one_dof_joint(data, body, b, &axis, true),
            JointKind::Prismatic(axis) => one_dof_joint(data, body, b, &axis, false),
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
    data.mass_valid = false;
    data.bias_valid = false;
    for cached in &mut data.point_jacobians {
        cached.valid = false;
    }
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
fn one_dof_joint(data: &mut Data, body: &Body, b: usize, axis: &Vector3<f64>, revolute: bool) {
    let parent = body.parent;
    let qj = data.q[body.q_index];
    // The joint frame in world (parent pose times the constant placement), then the joint motion.
    let parent_pose = &data.body_pose[parent];
    let joint_rotation = parent_pose.rotation * body.placement.rotation;
    let mut translation =
        parent_pose.translation.vector + parent_pose.rotation * body.placement.translation.vector;
    let a = rotate_axis(&joint_rotation, axis);
    let (rotation, s) = if revolute {
        // Rotation about the axis through the body origin.
        (
            turn(&joint_rotation, axis, qj),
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

/// Index of `axis` if it is a coordinate axis (most URDF joints turn about x, y or z).
fn coordinate(axis: &Vector3<f64>) -> Option<usize> {
    (0..3).find(|&k| axis[k] == 1.0 && axis[(k + 1) % 3] == 0.0 && axis[(k + 2) % 3] == 0.0)
}

/// `rotation * axis`, a column of the rotation matrix for a coordinate axis.
#[inline]
fn rotate_axis(rotation: &UnitQuaternion<f64>, axis: &Vector3<f64>) -> Vector3<f64> {
    let (w, x, y, z) = (rotation.w, rotation.i, rotation.j, rotation.k);
    match coordinate(axis) {
        Some(0) => Vector3::new(
            1.0 - 2.0 * (y * y + z * z),
            2.0 * (x * y + w * z),
            2.0 * (x * z - w * y),
        ),
        Some(1) => Vector3::new(
            2.0 * (x * y - w * z),
            1.0 - 2.0 * (x * x + z * z),
            2.0 * (y * z + w * x),
        ),
        Some(_) => Vector3::new(
            2.0 * (x * z + w * y),
            2.0 * (y * z - w * x),
            1.0 - 2.0 * (x * x + y * y),
        ),
        None => rotation * axis,
    }
}

/// `rotation` followed by a turn of `angle` about `axis` (in the rotated frame); half the
/// products of a general quaternion product for a coordinate axis.
#[inline]
fn turn(rotation: &UnitQuaternion<f64>, axis: &Vector3<f64>, angle: f64) -> UnitQuaternion<f64> {
    let (s, c) = (0.5 * angle).sin_cos();
    let (w, x, y, z) = (rotation.w, rotation.i, rotation.j, rotation.k);
    let q = match coordinate(axis) {
        Some(0) => Quaternion::new(c * w - s * x, c * x + s * w, c * y + s * z, c * z - s * y),
        Some(1) => Quaternion::new(c * w - s * y, c * x - s * z, c * y + s * w, c * z + s * x),
        Some(_) => Quaternion::new(c * w - s * z, c * x + s * y, c * y - s * x, c * z + s * w),
        None => {
            return rotation * UnitQuaternion::from_axis_angle(&Unit::new_unchecked(*axis), angle)
        }
    };
    UnitQuaternion::new_unchecked(q)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn coordinate_axis_shortcuts_match_the_general_products() {
        let rotation = UnitQuaternion::from_euler_angles(0.3, -1.2, 2.1);
        let general = Vector3::new(0.6, 0.0, 0.8);
        for axis in [Vector3::x(), Vector3::y(), Vector3::z(), general] {
            let expected = rotation * axis;
            assert!((rotate_axis(&rotation, &axis) - expected).norm() < 1e-15);
            let expected =
                rotation * UnitQuaternion::from_axis_angle(&Unit::new_unchecked(axis), 0.7);
            assert!(turn(&rotation, &axis, 0.7).angle_to(&expected) < 1e-7);
            assert!((turn(&rotation, &axis, 0.7).coords - expected.coords).norm() < 1e-15);
        }
    }
}
