//! Centroidal momentum (Orin, Goswami and Lee 2013): linear and angular momentum about the CoM.

use nalgebra::{DMatrix, Dyn, Matrix, StorageMut, Vector6};

use super::crba::{update_composites, update_inertias};
use super::data::Data;
use super::model::Model;
use super::spatial::Force;

/// Centroidal momentum `[linear; angular about the CoM]` in world axes.
pub fn centroidal_momentum(model: &Model, data: &mut Data) -> Vector6<f64> {
    update_inertias(model, data);
    let mut total = Force::default();
    for (inertia, velocity) in data.inertia.iter().zip(&data.body_velocity) {
        total += inertia.momentum(velocity);
    }
    about_com(model, data, &total)
}

/// `[linear; angular about the CoM]` of a spatial momentum (or its rate) about the world origin.
fn about_com(model: &Model, data: &Data, total: &Force) -> Vector6<f64> {
    let com = super::com::center_of_mass(model, data);
    let angular = total.ang - com.cross(&total.lin);
    Vector6::new(
        total.lin.x,
        total.lin.y,
        total.lin.z,
        angular.x,
        angular.y,
        angular.z,
    )
}

/// Centroidal momentum matrix `A` (6 x nv) with `h = A v`.
pub fn centroidal_momentum_matrix(model: &Model, data: &mut Data, out: &mut DMatrix<f64>) {
    centroidal_momentum_matrix_into(model, data, out);
}

/// [`centroidal_momentum_matrix`] into any 6 x nv matrix storage.
pub fn centroidal_momentum_matrix_into<S: StorageMut<f64, Dyn, Dyn>>(
    model: &Model,
    data: &mut Data,
    out: &mut Matrix<f64, Dyn, Dyn, S>,
) {
    debug_assert_eq!(out.shape(), (6, model.nv));
    update_composites(model, data);
    let com = data.composite[0].com();
    for j in 0..model.nv {
        // Column j: momentum of the subtree moved by dof j, its moment taken about the CoM.
        let momentum = data.composite[model.dof_body[j]].momentum(&data.dof_motion[j]);
        let angular = momentum.ang - com.cross(&momentum.lin);
        for r in 0..3 {
            out[(r, j)] = momentum.lin[r];
            out[(r + 3, j)] = angular[r];
        }
    }
}

/// `Ȧ v`, the rate of the centroidal momentum at zero joint acceleration
/// (`[linear; angular about the CoM]`, world axes): `ḣ_G = A qddot + Ȧ v`.
///
/// The rate of the spatial momentum about the world origin is `Σ_b I_b a_b + v_b ×* I_b v_b`
/// (`a_b` the bodies' accelerations at zero joint acceleration); about the moving CoM `c` the
/// angular part loses `c × ḣ_lin` (and `ċ × h_lin = ċ × m ċ = 0`).
pub fn centroidal_momentum_jdot_v(model: &Model, data: &mut Data) -> Vector6<f64> {
    update_inertias(model, data);
    let mut total = Force::default();
    for ((inertia, velocity), bias) in data
        .inertia
        .iter()
        .zip(&data.body_velocity)
        .zip(&data.body_bias_acceleration)
    {
        total += inertia.momentum(bias) + velocity.cross_force(&inertia.momentum(velocity));
    }
    about_com(model, data, &total)
}
