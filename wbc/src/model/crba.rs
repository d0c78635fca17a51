//! Joint-space mass matrix by the composite-rigid-body algorithm, in world axes.

use nalgebra::{DMatrix, Matrix3};

use super::data::Data;
use super::model::Model;
use super::spatial::Inertia;

/// World inertia of every body at the current configuration (cached until the next state).
pub(crate) fn update_inertias(model: &Model, data: &mut Data) {
    if data.inertia_valid {
        return;
    }
    for (b, body) in model.bodies.iter().enumerate() {
        let pose = &data.body_pose[b];
        let r = *pose.rotation.to_rotation_matrix().matrix();
        let com = pose.translation.vector + r * body.com;
        let inertia_com = rotate_symmetric(&r, &body.inertia_com);
        data.inertia[b] = Inertia::from_com(body.mass, &com, &inertia_com);
    }
    data.inertia_valid = true;
}

/// `r s rᵀ` for a symmetric `s`, computing its six distinct entries only.
fn rotate_symmetric(r: &Matrix3<f64>, s: &Matrix3<f64>) -> Matrix3<f64> {
    let rs = r * s;
    let entry = |i: usize, j: usize| rs.row(i).dot(&r.row(j));
    let (xx, xy, xz) = (entry(0, 0), entry(0, 1), entry(0, 2));
    let (yy, yz, zz) = (entry(1, 1), entry(1, 2), entry(2, 2));
    Matrix3::new(xx, xy, xz, xy, yy, yz, xz, yz, zz)
}

/// Inertia of the subtree of every body (cached until the next state).
pub(crate) fn update_composites(model: &Model, data: &mut Data) {
    update_inertias(model, data);
    if data.composite_valid {
        return;
    }
    data.composite.copy_from_slice(&data.inertia);
    // Children have larger indices than their parents: one backward sweep sums the subtrees.
    for b in (1..model.bodies.len()).rev() {
        let child = data.composite[b];
        data.composite[model.bodies[b].parent] += child;
    }
    data.composite_valid = true;
}

/// Joint-space mass matrix `M(q)` at the state of the last `set_state`, full and symmetric,
/// armature added on the diagonal (equals MuJoCo's `mj_fullM`).
pub fn mass_matrix<'a>(model: &Model, data: &'a mut Data) -> &'a DMatrix<f64> {
    // Computed once per state (and armature): a stack update reads it several times.
    if data.mass_valid && data.mass_armature == model.armature {
        return &data.mass_matrix;
    }
    update_composites(model, data);
    for j in 0..model.nv {
        // Momentum of the subtree moved by dof j; its power on each ancestor dof is M[k, j].
        let momentum = data.composite[model.dof_body[j]].momentum(&data.dof_motion[j]);
        let mut dof = Some(j);
        while let Some(k) = dof {
            let m = data.dof_motion[k].dot(&momentum);
            data.mass_matrix[(k, j)] = m;
            data.mass_matrix[(j, k)] = m;
            dof = model.dof_parent[k];
        }
    }
    for (j, a) in model.armature.iter().enumerate() {
        let d = model.joint_v_index(j);
        data.mass_matrix[(d, d)] += a;
    }
    data.mass_armature.copy_from(&model.armature);
    data.mass_valid = true;
    &data.mass_matrix
}
