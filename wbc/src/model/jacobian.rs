//! Frame Jacobians, frame velocities and `Jdot v`, all `[linear; angular]` in world axes.

use nalgebra::{DMatrix, Dyn, Matrix, Point3, StorageMut, Vector3, Vector6};

use super::data::{Data, PointJacobian};
use super::model::{FrameId, Model};

/// World position of the point at `offset` (frame axes) fixed in frame `f`.
fn point(data: &Data, f: FrameId, offset: &Vector3<f64>) -> Vector3<f64> {
    (data.frame_pose[f] * Point3::from(*offset)).coords
}

/// Stack a linear and an angular part.
fn stack(lin: &Vector3<f64>, ang: &Vector3<f64>) -> Vector6<f64> {
    Vector6::new(lin.x, lin.y, lin.z, ang.x, ang.y, ang.z)
}

/// Jacobian (6 x nv, `[linear; angular]`, world axes) of the origin of frame `f`, as MuJoCo's
/// `mj_jacBody`. `out` must be 6 x nv.
pub fn frame_jacobian(model: &Model, data: &Data, f: FrameId, out: &mut DMatrix<f64>) {
    frame_jacobian_into(model, data, f, &Vector3::zeros(), out);
}

/// Jacobian of the point at `offset` (in frame axes) fixed in frame `f`. `out` must be 6 x nv.
pub fn frame_jacobian_at(
    model: &Model,
    data: &Data,
    f: FrameId,
    offset: &Vector3<f64>,
    out: &mut DMatrix<f64>,
) {
    frame_jacobian_into(model, data, f, offset, out);
}

/// [`frame_jacobian_at`] into any 6 x nv matrix storage (e.g. a view of a NumPy array).
pub fn frame_jacobian_into<S: StorageMut<f64, Dyn, Dyn>>(
    model: &Model,
    data: &Data,
    f: FrameId,
    offset: &Vector3<f64>,
    out: &mut Matrix<f64, Dyn, Dyn, S>,
) {
    debug_assert_eq!(out.shape(), (6, model.nv));
    out.fill(0.0);
    let p = point(data, f, offset);
    // Only the dofs on the path from the world to the frame's body move it.
    let mut dof = model.bodies[model.frames[f].body].last_support_dof;
    while let Some(d) = dof {
        let s = &data.dof_motion[d];
        let lin = s.velocity_at(&p);
        for r in 0..3 {
            out[(r, d)] = lin[r];
            out[(r + 3, d)] = s.ang[r];
        }
        dof = model.dof_parent[d];
    }
}

/// [`frame_jacobian_at`] of the current state, computed once per state: the first call for a
/// point after [`set_state`](super::set_state) computes it into `data`'s cache, the next ones
/// read it there (a control step reads a contact's Jacobian in several tasks and constraints).
///
/// The cache holds as many entries as the most points asked for in one state: an entry not
/// asked for since the last state change is reused for a new point.
pub fn point_jacobian<'a>(
    model: &Model,
    data: &'a mut Data,
    f: FrameId,
    offset: &Vector3<f64>,
) -> &'a DMatrix<f64> {
    let cache = &data.point_jacobians;
    let found = cache
        .iter()
        .position(|e| e.frame == f && e.offset == *offset);
    let i = match found {
        Some(i) if cache[i].valid => return &data.point_jacobians[i].jacobian,
        Some(i) => i,
        None => match cache.iter().position(|e| !e.valid) {
            Some(stale) => stale,
            None => {
                data.point_jacobians.push(PointJacobian {
                    frame: f,
                    offset: *offset,
                    valid: false,
                    jacobian: DMatrix::zeros(6, model.nv),
                });
                data.point_jacobians.len() - 1
            }
        },
    };
    // Out of the cache while it is computed from the rest of `data` (no allocation: the
    // placeholder is an empty matrix).
    let mut jacobian =
        std::mem::replace(&mut data.point_jacobians[i].jacobian, DMatrix::zeros(0, 0));
    frame_jacobian_into(model, data, f, offset, &mut jacobian);
    let entry = &mut data.point_jacobians[i];
    *entry = PointJacobian {
        frame: f,
        offset: *offset,
        valid: true,
        jacobian,
    };
    &entry.jacobian
}

/// Velocity `[linear; angular]` (world axes) of the origin of frame `f`, equal to `J v`.
pub fn frame_velocity(model: &Model, data: &Data, f: FrameId) -> Vector6<f64> {
    frame_velocity_at(model, data, f, &Vector3::zeros())
}

/// Velocity `[linear; angular]` (world axes) of the point at `offset` (frame axes) fixed in
/// frame `f`, equal to [`frame_jacobian_at`] times `v`.
pub fn frame_velocity_at(
    model: &Model,
    data: &Data,
    f: FrameId,
    offset: &Vector3<f64>,
) -> Vector6<f64> {
    let velocity = &data.body_velocity[model.frames[f].body];
    let p = point(data, f, offset);
    stack(&velocity.velocity_at(&p), &velocity.ang)
}

/// `Jdot v` of the origin of frame `f`: its acceleration `[linear; angular]` at zero joint
/// acceleration (linear part: the classical acceleration of the point).
pub fn frame_jdot_v(model: &Model, data: &Data, f: FrameId) -> Vector6<f64> {
    frame_jdot_v_at(model, data, f, &Vector3::zeros())
}

/// `Jdot v` of the point at `offset` (frame axes) fixed in frame `f`.
pub fn frame_jdot_v_at(
    model: &Model,
    data: &Data,
    f: FrameId,
    offset: &Vector3<f64>,
) -> Vector6<f64> {
    let body = model.frames[f].body;
    let (a, v) = (
        &data.body_bias_acceleration[body],
        &data.body_velocity[body],
    );
    let p = point(data, f, offset);
    // Classical acceleration of a body point: spatial acceleration + w x (velocity of the point).
    let lin = a.velocity_at(&p) + v.ang.cross(&v.velocity_at(&p));
    stack(&lin, &a.ang)
}
