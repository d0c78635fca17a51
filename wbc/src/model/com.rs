//! Centre of mass, its Jacobian and `Jdot v`.

use nalgebra::{DMatrix, Dyn, Matrix, Point3, StorageMut, Vector3};

use super::crba::{update_composites, update_inertias};
use super::data::Data;
use super::model::Model;

/// Centre of mass of the whole robot in world coordinates (MuJoCo's `subtree_com[0]`).
pub fn center_of_mass(model: &Model, data: &Data) -> Vector3<f64> {
    let first_moment: Vector3<f64> = model
        .bodies
        .iter()
        .zip(&data.body_pose)
        .map(|(body, pose)| (pose * Point3::from(body.com)).coords * body.mass)
        .sum();
    first_moment / model.total_mass
}

/// Jacobian (3 x nv) of the centre of mass (MuJoCo's `mj_jacSubtreeCom` of the root).
pub fn com_jacobian(model: &Model, data: &mut Data, out: &mut DMatrix<f64>) {
    com_jacobian_into(model, data, out);
}

/// [`com_jacobian`] into any 3 x nv matrix storage.
pub fn com_jacobian_into<S: StorageMut<f64, Dyn, Dyn>>(
    model: &Model,
    data: &mut Data,
    out: &mut Matrix<f64, Dyn, Dyn, S>,
) {
    debug_assert_eq!(out.shape(), (3, model.nv));
    update_composites(model, data);
    for j in 0..model.nv {
        // Column j: linear momentum of the subtree that dof j moves, over the total mass.
        let momentum = data.composite[model.dof_body[j]].momentum(&data.dof_motion[j]);
        for r in 0..3 {
            out[(r, j)] = momentum.lin[r] / model.total_mass;
        }
    }
}

/// `Jdot v` of the centre of mass: its acceleration at zero joint acceleration.
pub fn com_jdot_v(model: &Model, data: &mut Data) -> Vector3<f64> {
    update_inertias(model, data);
    let mut sum = Vector3::zeros();
    for b in 0..model.bodies.len() {
        let (a, v, inertia) = (
            &data.body_bias_acceleration[b],
            &data.body_velocity[b],
            &data.inertia[b],
        );
        // m a_c = m a_O + alpha x h + w x (m v_c), with m v_c = m v_O + w x h.
        let momentum = v.lin * inertia.mass + v.ang.cross(&inertia.h);
        sum += a.lin * inertia.mass + a.ang.cross(&inertia.h) + v.ang.cross(&momentum);
    }
    sum / model.total_mass
}
